#include "laws/laws.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace ts::laws {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const FamilyInfo kInfo[] = {
    {Family::Log, "log", 2, {"a", "b", nullptr}, "Indraratna et al. 2001/2011, S = a + b ln N"},
    {Family::Power, "power", 3, {"K1", "m", "K2"}, "Shenton 1985 (generalised), S = K1 N^m + K2 N"},
    {Family::Sato, "sato", 3, {"gamma", "alpha", "beta"}, "Sato 1995, S = gamma (1 - exp(-alpha N)) + beta N"},
    {Family::Hyperbolic, "hyperbolic", 2, {"A", "B", nullptr}, "hyperbolic, S = N / (A + B N)"},
    {Family::BreakageHyperbolic, "breakage_hyperbolic", 2, {"B_inf", "N_h", nullptr},
     "B = B_inf N / (N_h + N)"},
    {Family::BreakageLog, "breakage_log", 2, {"b0", "b1", nullptr}, "B = b0 + b1 ln N"},
};

}  // namespace

const FamilyInfo& info(Family f) { return kInfo[static_cast<int>(f)]; }

bool parse_family(std::string_view name, Family& out) {
  for (const FamilyInfo& i : kInfo) {
    if (name == i.name) {
      out = i.family;
      return true;
    }
  }
  return false;
}

double Law::value(double n) const {
  if (!(n > 0.0)) return 0.0;
  switch (family) {
    case Family::Log:
    case Family::BreakageLog:
      return n < 1.0 ? p[0] * n : p[0] + p[1] * std::log(n);
    case Family::Power:
      return p[0] * std::pow(n, p[1]) + p[2] * n;
    case Family::Sato:
      return p[0] * -std::expm1(-p[1] * n) + p[2] * n;
    case Family::Hyperbolic:
      return n / (p[0] + p[1] * n);
    case Family::BreakageHyperbolic:
      return p[0] * n / (p[1] + n);
  }
  return 0.0;
}

double Law::derivative(double n) const {
  if (n < 0.0) return 0.0;
  switch (family) {
    case Family::Log:
    case Family::BreakageLog:
      return n < 1.0 ? p[0] : p[1] / n;
    case Family::Power:
      // K1 m N^(m-1) + K2; at N = 0 pow gives the limits (infinite for m < 1, K1 for m = 1).
      return (p[0] > 0.0 ? p[0] * p[1] * std::pow(n, p[1] - 1.0) : 0.0) + p[2];
    case Family::Sato:
      return p[0] * p[1] * std::exp(-p[1] * n) + p[2];
    case Family::Hyperbolic: {
      const double d = p[0] + p[1] * n;
      return p[0] / (d * d);
    }
    case Family::BreakageHyperbolic: {
      const double d = p[1] + n;
      return p[0] * p[1] / (d * d);
    }
  }
  return 0.0;
}

void Law::param_gradient(double n, double* g) const {
  const int k = info(family).n_params;
  for (int i = 0; i < k; ++i) g[i] = 0.0;
  if (!(n > 0.0)) return;
  switch (family) {
    case Family::Log:
    case Family::BreakageLog:
      if (n < 1.0) {
        g[0] = n;
      } else {
        g[0] = 1.0;
        g[1] = std::log(n);
      }
      return;
    case Family::Power: {
      const double nm = std::pow(n, p[1]);
      g[0] = nm;
      g[1] = p[0] * nm * std::log(n);
      g[2] = n;
      return;
    }
    case Family::Sato:
      g[0] = -std::expm1(-p[1] * n);
      g[1] = p[0] * n * std::exp(-p[1] * n);
      g[2] = n;
      return;
    case Family::Hyperbolic: {
      const double d = p[0] + p[1] * n;
      g[0] = -n / (d * d);
      g[1] = -n * n / (d * d);
      return;
    }
    case Family::BreakageHyperbolic: {
      const double d = p[1] + n;
      g[0] = n / d;
      g[1] = -p[0] * n / (d * d);
      return;
    }
  }
}

double Law::inverse(double s) const {
  if (!(s > 0.0)) return 0.0;
  if (std::isnan(s)) return std::numeric_limits<double>::quiet_NaN();
  switch (family) {
    case Family::Log:
    case Family::BreakageLog:
      if (s < p[0]) return p[0] > 0.0 ? s / p[0] : 0.0;
      return p[1] > 0.0 ? std::exp((s - p[0]) / p[1]) : (s == p[0] ? 1.0 : kInf);
    case Family::Hyperbolic:
      return s * p[1] < 1.0 ? p[0] * s / (1.0 - p[1] * s) : kInf;
    case Family::BreakageHyperbolic:
      return s < p[0] ? p[1] * s / (p[0] - s) : kInf;
    case Family::Power:
    case Family::Sato:
      break;
  }
  // Monotone root find: bracket by doubling, then Newton steps kept inside the bracket
  // (bisection when Newton would leave it or stalls).
  double lo = 0.0, hi = 1.0;
  while (value(hi) < s) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e300) return kInf;
  }
  double n = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double f = value(n) - s;
    if (f == 0.0) return n;
    if (f < 0.0) lo = n; else hi = n;
    const double d = derivative(n);
    double next = d > 0.0 && std::isfinite(d) ? n - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - n) <= 1e-15 * std::max(1.0, n) || hi - lo <= 1e-15 * std::max(1.0, hi)) return next;
    n = next;
  }
  return n;
}

Law Law::scaled(double c) const {
  Law out = *this;
  switch (family) {
    case Family::Log:
    case Family::BreakageLog:
      out.p[0] *= c;
      out.p[1] *= c;
      break;
    case Family::Power:
    case Family::Sato:
      out.p[0] *= c;
      out.p[2] *= c;
      break;
    case Family::Hyperbolic:
      out.p[0] /= c;
      out.p[1] /= c;
      break;
    case Family::BreakageHyperbolic:
      out.p[0] *= c;
      break;
  }
  return out;
}

std::string Law::check() const {
  const FamilyInfo& fi = info(family);
  for (int i = 0; i < fi.n_params; ++i) {
    if (!std::isfinite(p[i])) return std::string(fi.name) + ": parameter " + fi.param_names[i] + " is not finite";
    if (p[i] < 0.0) return std::string(fi.name) + ": parameter " + fi.param_names[i] + " must be >= 0";
  }
  if (family == Family::Hyperbolic && !(p[0] > 0.0)) return "hyperbolic: A must be > 0";
  if (family == Family::BreakageHyperbolic && !(p[1] > 0.0)) return "breakage_hyperbolic: N_h must be > 0";
  if (family == Family::Power && !(p[1] > 0.0)) return "power: m must be > 0";
  return {};
}

std::string Law::to_text() const {
  const FamilyInfo& fi = info(family);
  std::string out;
  char buf[64];
  for (int i = 0; i < fi.n_params; ++i) {
    auto r = std::to_chars(buf, buf + sizeof buf, p[i]);
    out += (i ? " " : "") + std::string(fi.param_names[i]) + "=" + std::string(buf, r.ptr);
  }
  return out;
}

std::string Law::parse(Family f, std::string_view text, Law& out) {
  const FamilyInfo& fi = info(f);
  out = Law{};
  out.family = f;
  bool seen[kMaxParams] = {};
  std::size_t pos = 0;
  while (pos < text.size()) {
    while (pos < text.size() && (text[pos] == ' ' || text[pos] == ',' || text[pos] == ';')) ++pos;
    if (pos >= text.size()) break;
    const std::size_t eq = text.find('=', pos);
    if (eq == std::string_view::npos) return "expected name=value in \"" + std::string(text) + "\"";
    const std::string_view name = text.substr(pos, eq - pos);
    std::size_t end = eq + 1;
    while (end < text.size() && text[end] != ' ' && text[end] != ',' && text[end] != ';') ++end;
    int k = -1;
    for (int i = 0; i < fi.n_params; ++i)
      if (name == fi.param_names[i]) k = i;
    if (k < 0) return std::string(fi.name) + ": unknown parameter \"" + std::string(name) + "\"";
    double v = 0.0;
    const auto r = std::from_chars(text.data() + eq + 1, text.data() + end, v);
    if (r.ec != std::errc() || r.ptr != text.data() + end) {
      return std::string(fi.name) + ": parameter " + std::string(name) + " is not a number";
    }
    out.p[static_cast<std::size_t>(k)] = v;
    seen[k] = true;
    pos = end;
  }
  for (int i = 0; i < fi.n_params; ++i)
    if (!seen[i]) return std::string(fi.name) + ": parameter " + fi.param_names[i] + " is missing";
  return out.check();
}

}  // namespace ts::laws
