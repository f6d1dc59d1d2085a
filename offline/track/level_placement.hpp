// Whole-width, level placement of a lift's grains (issue 16): each grain is laid on a broad side
// and put where its top comes to rest lowest over the surface so far, as the lab's raking leaves
// a lift. Used by the sample preparation (sample.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/vec2.hpp"
#include "dem/world.hpp"
#include "track/grains.hpp"

namespace ts::track {

// Rotates a filled grain about its centroid (the frame origin) by `turn` (rad).
void turn_fill(FilledGrain& f, double turn);

// Whole-width placement (issue 16): each grain of a lift goes where its top comes to rest
// lowest over the surface so far (the surface as a height map in bins of 2.5 mm, updated with every
// grain placed), as a lift raked level before compaction; ties within 2 mm are broken at random.
// Returns the grain centre (its discs' frame origin).
class LevelPlacer {
 public:
  LevelPlacer(const dem::World& w, double width) : bin_(2.5e-3), width_(width) {
    h_.assign(static_cast<std::size_t>(std::ceil(width / bin_)), 0.0);
    const auto& d = w.discs;
    for (std::size_t i = 0; i < d.size(); ++i) cover(d.x[i], d.y[i], d.radius[i]);
  }
  // Turns the grain to lie flat (the lab's raking and compaction lay grains on their broad
  // side): of twelve turns by 30 degrees, one at random of those whose height is within 10 % of
  // the lowest. Returns the turn (rad); `f` is turned in place.
  static double lay_flat(FilledGrain& f, std::mt19937_64& rng) {
    std::vector<double> height(12);
    for (int k = 0; k < 12; ++k) {
      const double a = k * M_PI / 6.0, ca = std::cos(a), sa = std::sin(a);
      double lo = 1e300, hi = -1e300;
      for (const Circle& d : f.discs) {
        const double y = sa * d.x + ca * d.y;
        lo = std::min(lo, y - d.r), hi = std::max(hi, y + d.r);
      }
      height[static_cast<std::size_t>(k)] = hi - lo;
    }
    const double h0 = *std::min_element(height.begin(), height.end());
    std::vector<int> flat;
    for (int k = 0; k < 12; ++k) if (height[static_cast<std::size_t>(k)] <= 1.1 * h0) flat.push_back(k);
    const double turn = flat[std::uniform_int_distribution<std::size_t>(0, flat.size() - 1)(rng)] * M_PI / 6.0;
    turn_fill(f, turn);
    return turn;
  }
  dem::Vec2 place(const FilledGrain& f, std::mt19937_64& rng) {
    double lo = 1e300, hi = -1e300;
    for (const Circle& d : f.discs) lo = std::min(lo, d.x - d.r), hi = std::max(hi, d.x + d.r);
    const double x_first = -lo + 1e-3, x_last = width_ - hi - 1e-3;
    if (x_last < x_first) throw std::invalid_argument("sample.width: a grain of " + std::to_string(hi - lo) +
                                                      " m does not fit the box");
    double up = -1e300;  // the grain's top above its centre
    for (const Circle& d : f.discs) up = std::max(up, d.y + d.r);
    std::vector<dem::Vec2> spot;
    double best = 1e300;
    for (double xc = x_first;; xc += bin_) {
      xc = std::min(xc, x_last);
      const double yc = rest_height(f, xc);
      spot.push_back({xc, yc});
      best = std::min(best, yc + up);
      if (xc >= x_last) break;
    }
    // Where the grain's top comes to rest lowest: hollows fill first, the surface stays level.
    std::vector<dem::Vec2> low;
    for (const dem::Vec2& s : spot) if (s.y + up <= best + 2e-3) low.push_back(s);
    const dem::Vec2 at = low[std::uniform_int_distribution<std::size_t>(0, low.size() - 1)(rng)];
    for (const Circle& d : f.discs) cover(at.x + d.x, at.y + d.y, d.r);
    return at;
  }

 private:
  // Calls f(bin, half) for every bin a disc at x spans, `half` the disc's largest half-height
  // over the bin (so a surface taken from tops and bottoms per bin is conservative: no overlap).
  template <class F>
  void bins_under(double x, double r, F&& f) const {
    const double b0 = std::max(0.0, std::floor((x - r) / bin_)), b1 = std::floor((x + r) / bin_);
    for (double b = b0; b <= b1 && b < static_cast<double>(h_.size()); ++b) {
      const double u = std::max({0.0, b * bin_ - x, x - (b + 1.0) * bin_});  // distance to the bin
      if (u <= r) f(static_cast<std::size_t>(b), std::sqrt(r * r - u * u));
    }
  }
  void cover(double x, double y, double r) {
    bins_under(x, r, [&](std::size_t k, double half) { h_[k] = std::max(h_[k], y + half); });
  }
  // Lowest centre height at which the grain, centred at xc, clears the surface by 1 mm.
  double rest_height(const FilledGrain& f, double xc) const {
    double yc = -1e300;
    for (const Circle& d : f.discs) {
      bins_under(xc + d.x, d.r, [&](std::size_t k, double half) { yc = std::max(yc, h_[k] + half - d.y + 1e-3); });
    }
    return yc;
  }
  double bin_, width_;
  std::vector<double> h_;
};


}  // namespace ts::track
