#include "track/grains.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace ts::track {
namespace {

using dem::cross;
using dem::dot;
using dem::norm;

std::vector<Vec2> convex_hull(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  if (p.size() < 3) return p;
  std::vector<Vec2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0.0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0.0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

double segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double L2 = dot(ab, ab);
  double s = L2 > 0.0 ? dot(p - a, ab) / L2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return norm(p - (a + s * ab));
}

Polygon normalised(std::vector<Vec2> raw) {
  Polygon p{std::move(raw)};
  double a2 = 0.0;
  for (std::size_t i = 0; i < p.v.size(); ++i) a2 += cross(p.v[i], p.v[(i + 1) % p.v.size()]);
  if (a2 < 0.0) std::reverse(p.v.begin(), p.v.end());
  const Vec2 c = p.centroid();
  const double w = p.min_width();
  return p.transformed(1.0 / w, 0.0, {-c.x / w, -c.y / w});
}

}  // namespace

double Polygon::area() const {
  double a2 = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) a2 += cross(v[i], v[(i + 1) % v.size()]);
  return 0.5 * a2;
}

Vec2 Polygon::centroid() const {
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vec2 p = v[i], q = v[(i + 1) % v.size()];
    const double c = cross(p, q);
    a2 += c;
    cx += (p.x + q.x) * c;
    cy += (p.y + q.y) * c;
  }
  return {cx / (3.0 * a2), cy / (3.0 * a2)};
}

// Rotating-calipers minimum width: for a convex polygon the minimum is attained with one side
// flush on an edge, so it is min over hull edges of the farthest vertex from that edge's line.
double Polygon::min_width() const {
  const std::vector<Vec2> h = convex_hull(v);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Vec2 a = h[i], b = h[(i + 1) % h.size()];
    const double L = norm(b - a);
    if (L <= 0.0) continue;
    double far = 0.0;
    for (const Vec2& p : h) far = std::max(far, std::fabs(cross(b - a, p - a)) / L);
    best = std::min(best, far);
  }
  return best;
}

double Polygon::max_length() const {
  double best = 0.0;
  for (const Vec2& a : v)
    for (const Vec2& b : v) best = std::max(best, norm(b - a));
  return best;
}

double Polygon::circumradius() const {
  const Vec2 c = centroid();
  double r = 0.0;
  for (const Vec2& p : v) r = std::max(r, norm(p - c));
  return r;
}

bool Polygon::contains(Vec2 p) const {
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y > p.y) != (v[j].y > p.y) &&
        p.x < (v[j].x - v[i].x) * (p.y - v[i].y) / (v[j].y - v[i].y) + v[i].x) {
      inside = !inside;
    }
  }
  return inside;
}

double Polygon::boundary_distance(Vec2 p) const {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < v.size(); ++i) d = std::min(d, segment_distance(p, v[i], v[(i + 1) % v.size()]));
  return d;
}

Polygon Polygon::transformed(double scale, double angle, Vec2 shift) const {
  const double c = std::cos(angle), s = std::sin(angle);
  Polygon out;
  out.v.reserve(v.size());
  for (const Vec2& p : v) out.v.push_back({scale * (c * p.x - s * p.y) + shift.x,
                                           scale * (s * p.x + c * p.y) + shift.y});
  return out;
}

// Hand-drawn angular outlines (not digitised from photographs): straight-sided polygons with
// 3-6 corners of 45-135 degrees and elongation (Feret length / width) from 1.25 to 2.4, the range of
// the 2D ballast outlines in Indraratna et al. (2010, Computers and Geotechnics) and Ngo et al.
// (2014), and inside the AS 2758.7 limit on misshapen particles (length/width ratio 3:1 at
// most a small fraction). Coordinates are arbitrary; each is normalised to unit width.
const std::vector<GrainTemplate>& grain_library() {
  static const std::vector<GrainTemplate> lib = [] {
    std::vector<GrainTemplate> t;
    t.push_back({"block", normalised({{0, 0}, {10, -1}, {14, 4}, {12, 10}, {5, 12}, {-1, 7}})});
    t.push_back({"wedge", normalised({{0, 0}, {16, 2}, {13, 9}, {3, 8}})});
    t.push_back({"elongated", normalised({{0, 1}, {8, -1}, {18, 1}, {19, 6}, {11, 9}, {1, 7}})});
    t.push_back({"triangular", normalised({{0, 0}, {14, 0}, {6, 11}})});
    t.push_back({"rhomboid", normalised({{0, 0}, {11, 1}, {16, 8}, {5, 8}})});
    t.push_back({"pentagonal", normalised({{0, 2}, {6, -1}, {13, 1}, {13, 8}, {5, 11}})});
    t.push_back({"slab", normalised({{0, 0}, {15, 0}, {17, 5}, {14, 9}, {1, 7}})});
    t.push_back({"chisel", normalised({{0, 3}, {4, 0}, {13, 0}, {16, 4}, {12, 10}, {3, 9}})});
    return t;
  }();
  return lib;
}

std::size_t template_index(const std::string& name) {
  const auto& lib = grain_library();
  for (std::size_t i = 0; i < lib.size(); ++i)
    if (lib[i].name == name) return i;
  std::string known;
  for (const auto& g : lib) known += (known.empty() ? "" : ", ") + g.name;
  throw std::invalid_argument("unknown grain template \"" + name + "\" (known: " + known + ")");
}

void SieveTable::validate() const {
  if (size.size() != passing.size()) throw std::invalid_argument("sieve sizes and passing fractions differ in length");
  if (size.size() < 2) throw std::invalid_argument("a sieve table needs at least two sieves");
  for (std::size_t i = 0; i < size.size(); ++i) {
    if (!(size[i] > 0.0) || !std::isfinite(size[i])) throw std::invalid_argument("sieve sizes must be > 0");
    if (!(passing[i] >= 0.0 && passing[i] <= 1.0)) throw std::invalid_argument("passing must be within 0-100 %");
    if (i > 0 && !(size[i] > size[i - 1])) throw std::invalid_argument("sieve sizes must be strictly ascending");
    if (i > 0 && passing[i] < passing[i - 1]) throw std::invalid_argument("passing must not decrease with size");
  }
  if (passing.back() != 1.0) throw std::invalid_argument("the largest sieve must pass 100 %");
  if (passing.front() >= 1.0) throw std::invalid_argument("the smallest sieve already passes 100 %");
}

double SieveTable::passing_at(double d) const {
  if (d <= size.front()) return passing.front();
  if (d >= size.back()) return 1.0;
  std::size_t k = 1;
  while (size[k] < d) ++k;
  const double s = std::log(d / size[k - 1]) / std::log(size[k] / size[k - 1]);
  return passing[k - 1] + s * (passing[k] - passing[k - 1]);
}

double SieveTable::size_at(double f) const {
  if (f <= passing.front()) return size.front();
  std::size_t k = 1;
  while (k < size.size() - 1 && passing[k] < f) ++k;
  const double span = passing[k] - passing[k - 1];
  const double s = span > 0.0 ? (f - passing[k - 1]) / span : 1.0;
  return size[k - 1] * std::pow(size[k] / size[k - 1], s);
}

SieveTable default_ballast_gradation() {
  // Sieve (mm) and percent passing: a curve inside the AS 2758.7 ballast envelope whose d50
  // (log-linear) is 38 mm, the seed paper's value (its §2). See offline/track/README.md.
  SieveTable t;
  t.size = {13.2e-3, 19.0e-3, 26.5e-3, 37.5e-3, 53.0e-3, 63.0e-3};
  t.passing = {0.0, 0.03, 0.12, 0.48, 0.90, 1.0};
  return t;
}

FilledGrain fill_grain(const Polygon& outline, const FillSettings& st) {
  if (!(st.r_min > 0.0 && st.r_max >= st.r_min)) throw std::invalid_argument("disc radii: need 0 < r_min <= r_max");
  const double h = st.spacing_fraction * st.r_min;
  const double r_cap = std::max(st.r_min, std::min(st.r_max, st.max_radius_fraction * outline.min_width()));
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  for (const Vec2& p : outline.v) {
    xlo = std::min(xlo, p.x);
    xhi = std::max(xhi, p.x);
    ylo = std::min(ylo, p.y);
    yhi = std::max(yhi, p.y);
  }
  // Candidate points on a grid inside the outline: clearance to the boundary and to the discs.
  std::vector<double> px, py, db, dd;
  for (double y = ylo + 0.5 * h; y < yhi; y += h) {
    for (double x = xlo + 0.5 * h; x < xhi; x += h) {
      if (!outline.contains({x, y})) continue;
      const double b = outline.boundary_distance({x, y});
      if (b < st.r_min) continue;
      px.push_back(x);
      py.push_back(y);
      db.push_back(b);
      dd.push_back(std::numeric_limits<double>::infinity());
    }
  }
  FilledGrain g;
  g.outline_area = outline.area();
  g.touch_tolerance = h;
  while (static_cast<int>(g.discs.size()) < st.max_discs) {
    std::size_t best = px.size();
    double best_r = 0.0, best_gap = 0.0;
    const bool first = g.discs.empty();
    for (std::size_t k = 0; k < px.size(); ++k) {
      const double r = std::min({db[k], dd[k], r_cap});
      if (r < st.r_min) continue;
      const double gap = dd[k] - r;
      if (!first && gap > h) continue;  // must touch the cluster
      if (r > best_r || (r == best_r && gap < best_gap)) {
        best = k;
        best_r = r;
        best_gap = gap;
      }
    }
    if (best == px.size()) break;
    const Circle c{px[best], py[best], best_r};
    g.discs.push_back(c);
    g.disc_area += M_PI * best_r * best_r;
    for (std::size_t k = 0; k < px.size(); ++k) {
      const double d = std::hypot(px[k] - c.x, py[k] - c.y) - c.r;
      if (d < dd[k]) dd[k] = d;
    }
  }
  if (g.discs.empty()) {
    throw std::invalid_argument("grain too small: no disc of radius " + std::to_string(st.r_min) +
                                " m fits inside its outline");
  }
  return g;
}

std::vector<GrainSpec> draw_grains(const SieveTable& psd, double total_mass, double density,
                                   const std::vector<std::size_t>& templates, std::mt19937_64& rng) {
  psd.validate();
  if (templates.empty()) throw std::invalid_argument("no grain templates selected");
  const auto& lib = grain_library();
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<GrainSpec> out;
  double carried = 0.0;  // mass owed to (or by) the next interval, so totals stay exact
  for (std::size_t k = 1; k < psd.size.size(); ++k) {
    const double share = (psd.passing[k] - psd.passing[k - 1]) * total_mass + carried;
    double placed = 0.0;
    // Stratified sizes: a grain's log-size is drawn inside successive slices of the interval,
    // so even a few grains spread over it.
    for (int n = 0; share - placed > 0.0; ++n) {
      const double s = std::fmod(0.5 * (std::sqrt(5.0) - 1.0) * n + U(rng) * 0.25, 1.0);
      GrainSpec g;
      g.template_index = templates[static_cast<std::size_t>(U(rng) * static_cast<double>(templates.size())) % templates.size()];
      g.size = psd.size[k - 1] * std::pow(psd.size[k] / psd.size[k - 1], s);
      g.angle = 2.0 * M_PI * U(rng);
      g.mass = density * lib[g.template_index].outline.area() * g.size * g.size;
      // Take the grain if that leaves the interval closer to its share than not taking it.
      if (share - placed < 0.5 * g.mass) break;
      placed += g.mass;
      out.push_back(g);
    }
    carried = share - placed;
  }
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

double mass_passing(const std::vector<GrainSpec>& grains, double d) {
  double below = 0.0, total = 0.0;
  for (const GrainSpec& g : grains) {
    total += g.mass;
    if (g.size <= d) below += g.mass;
  }
  return total > 0.0 ? below / total : 0.0;
}

double mass_median_size(const std::vector<GrainSpec>& grains) {
  if (grains.empty()) return 0.0;
  std::vector<std::size_t> order(grains.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return grains[a].size < grains[b].size; });
  double total = 0.0;
  for (const GrainSpec& g : grains) total += g.mass;
  // Cumulative mass at each grain's centre; interpolate the size at half the total.
  double cum = 0.0, prev_mid = 0.0, prev_size = grains[order[0]].size;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const GrainSpec& g = grains[order[k]];
    const double mid = cum + 0.5 * g.mass;
    if (mid >= 0.5 * total) {
      if (k == 0) return g.size;
      const double s = (0.5 * total - prev_mid) / (mid - prev_mid);
      return prev_size * std::pow(g.size / prev_size, s);
    }
    cum += g.mass;
    prev_mid = mid;
    prev_size = g.size;
  }
  return grains[order.back()].size;
}

}  // namespace ts::track
