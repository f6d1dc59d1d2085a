#include "calibrate/regime.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>

namespace ts::calibrate {
namespace {

// The curve at N, linear in ln N between points, constant beyond the ends.
double at(const Series& s, double n) {
  if (n <= s.n.front()) return s.y.front();
  if (n >= s.n.back()) return s.y.back();
  const auto it = std::upper_bound(s.n.begin(), s.n.end(), n);
  const std::size_t i = static_cast<std::size_t>(it - s.n.begin());
  const double t = std::log(n / s.n[i - 1]) / std::log(s.n[i] / s.n[i - 1]);
  return s.y[i - 1] + t * (s.y[i] - s.y[i - 1]);
}

std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

const char* regime_name(Regime r) {
  switch (r) {
    case Regime::Shakedown: return "shakedown";
    case Regime::Ratcheting: return "ratcheting";
    case Regime::Collapse: return "collapse";
  }
  return "?";
}

Classified classify(const Series& s, const RegimeOptions& opt) {
  Classified c;
  if (s.n.empty()) return c;
  const double H = opt.thickness_mm;
  c.final_strain = s.y.back() / H;
  for (std::size_t i = 0; i < s.n.size(); ++i) {
    const double e = s.y[i] / H;
    if (e >= opt.failure_strain && c.n_failure == 0.0) c.n_failure = s.n[i];
    c.max_strain = std::max(c.max_strain, e);
  }
  const double n_end = s.n.back();
  const double decades = std::log10(n_end / s.n.front());
  const double gain = decades >= 1.0 ? s.y.back() - at(s, n_end / 10.0) : (decades > 0.0 ? (s.y.back() - s.y.front()) / decades : 0.0);
  c.last_decade_gain = s.y.back() > 0.0 ? gain / s.y.back() : 0.0;
  if (c.n_failure > 0.0)
    c.regime = Regime::Collapse;
  else if (c.last_decade_gain < opt.shakedown_rate)
    c.regime = Regime::Shakedown;
  else
    c.regime = Regime::Ratcheting;
  return c;
}

std::vector<std::string> collapse_boundary(const std::vector<Series>& data, const std::vector<Classified>& cls) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  struct Bracket {
    double ok_max = -kInf, fail_min = kInf;
  };
  std::map<std::pair<double, double>, Bracket> groups;  // (s3', q)
  for (std::size_t i = 0; i < data.size() && i < cls.size(); ++i) {
    const Series& s = data[i];
    if (!std::isfinite(s.frequency_hz)) continue;
    Bracket& b = groups[{s.confining_kpa, s.deviator_kpa}];
    if (cls[i].regime == Regime::Collapse)
      b.fail_min = std::min(b.fail_min, s.frequency_hz);
    else
      b.ok_max = std::max(b.ok_max, s.frequency_hz);
  }
  std::vector<std::string> out;
  for (const auto& [key, b] : groups) {
    std::string line = "s3' = " + g4(key.first) + " kPa, q = " + g4(key.second) + " kPa (q/s3' = " + g4(key.second / key.first) + "): ";
    if (b.fail_min == kInf)
      line += "no collapse up to " + g4(b.ok_max) + " Hz";
    else if (b.ok_max == -kInf)
      line += "collapse at every frequency tested (from " + g4(b.fail_min) + " Hz)";
    else if (b.ok_max < b.fail_min)
      line += "critical frequency between " + g4(b.ok_max) + " and " + g4(b.fail_min) + " Hz";
    else
      line += "collapse from " + g4(b.fail_min) + " Hz, but not at " + g4(b.ok_max) + " Hz (no single boundary)";
    out.push_back(line);
  }
  return out;
}

}  // namespace ts::calibrate
