#include "calibrate/hull.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ts::calibrate {
namespace {

// Relative tolerance of "the same level": the data write levels as decimals (230, 10, 15 Hz);
// 1e-9 only forgives round-off of ln and of the hull's cross products.
constexpr double kTol = 1e-9;

std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

using P = std::array<double, 2>;
double cross(const P& o, const P& a, const P& b) { return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]); }

// Andrew's monotone chain; collinear points dropped. One or two vertices when degenerate.
std::vector<P> convex_hull(std::vector<P> p) {
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<P> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0.0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0.0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// Inside the hull (or on its edge); a degenerate hull is a point or a segment.
bool in_hull(const std::vector<P>& h, const P& x) {
  const double eps = kTol * 10.0;
  if (h.size() == 1) return std::fabs(h[0][0] - x[0]) <= eps && std::fabs(h[0][1] - x[1]) <= eps;
  if (h.size() == 2) {
    const double len = std::hypot(h[1][0] - h[0][0], h[1][1] - h[0][1]);
    if (std::fabs(cross(h[0], h[1], x)) > eps * len) return false;
    const double t = ((x[0] - h[0][0]) * (h[1][0] - h[0][0]) + (x[1] - h[0][1]) * (h[1][1] - h[0][1])) / (len * len);
    return t >= -eps && t <= 1.0 + eps;
  }
  for (std::size_t i = 0; i < h.size(); ++i) {
    const P& a = h[i];
    const P& b = h[(i + 1) % h.size()];
    if (cross(a, b, x) < -eps * std::hypot(b[0] - a[0], b[1] - a[1])) return false;
  }
  return true;
}

void widen(Range& r, double v, bool first) {
  r.lo = first ? v : std::min(r.lo, v);
  r.hi = first ? v : std::max(r.hi, v);
}

std::string range_text(const Range& r, const char* unit) {
  return r.lo == r.hi ? g4(r.lo) + unit + " (one level)" : g4(r.lo) + "-" + g4(r.hi) + unit;
}

}  // namespace

bool Range::contains(double v) const {
  const double tol = kTol * std::max(std::fabs(lo), std::fabs(hi));
  return v >= lo - tol && v <= hi + tol;
}

DataHull data_hull(const std::vector<Series>& data) {
  DataHull h;
  std::vector<P> pts;
  for (const Series& s : data) {
    if (!std::isfinite(s.deviator_kpa) || !std::isfinite(s.confining_kpa) || !std::isfinite(s.frequency_hz)) continue;
    const bool first = h.empty;
    widen(h.deviator_kpa, s.deviator_kpa, first);
    widen(h.confining_kpa, s.confining_kpa, first);
    widen(h.stress_ratio, s.deviator_kpa / s.confining_kpa, first);
    widen(h.frequency_hz, s.frequency_hz, first);
    pts.push_back({std::log(s.confining_kpa), std::log(s.deviator_kpa)});
    h.empty = false;
  }
  h.load = convex_hull(pts);
  return h;
}

std::vector<std::string> DataHull::outside(double q, double s3, double f) const {
  std::vector<std::string> why;
  if (empty) return {"the data hold no conditions (q, s3', f) to compare with"};
  auto check = [&](const Range& r, double v, const char* name, const char* unit) {
    if (std::isfinite(v) && !r.contains(v))
      why.push_back(std::string(name) + " = " + g4(v) + unit + " is outside the data's " + range_text(r, unit));
  };
  check(deviator_kpa, q, "q", " kPa");
  check(confining_kpa, s3, "s3'", " kPa");
  if (std::isfinite(q) && std::isfinite(s3)) check(stress_ratio, q / s3, "q/s3'", "");
  check(frequency_hz, f, "f", " Hz");
  if (std::isfinite(q) && std::isfinite(s3) && q > 0.0 && s3 > 0.0 && !in_hull(load, {std::log(s3), std::log(q)})) {
    std::string v;
    for (const P& p : load) v += (v.empty() ? "" : ", ") + std::string("(") + g4(std::exp(p[0])) + ", " + g4(std::exp(p[1])) + ")";
    why.push_back("(s3', q) = (" + g4(s3) + ", " + g4(q) + ") kPa is outside the data's load hull with corners (s3', q) = " + v +
                  " kPa");
  }
  return why;
}

std::string DataHull::describe() const {
  if (empty) return "no conditions";
  return "q " + range_text(deviator_kpa, " kPa") + ", s3' " + range_text(confining_kpa, " kPa") + ", q/s3' " +
         range_text(stress_ratio, "") + ", f " + range_text(frequency_hz, " Hz");
}

}  // namespace ts::calibrate
