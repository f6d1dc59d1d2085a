#include "laws/factors.hpp"

#include <cmath>
#include <limits>

namespace ts::laws {
namespace {

double ln_h(double x) { return std::log(x) - std::log1p(-x); }

// ln(v / ref), 0 for a variable not given.
double ln_ratio(double v, double ref) { return std::isfinite(v) && v > 0.0 ? std::log(v / ref) : 0.0; }

}  // namespace

double FactorModel::factor(double q, double s3, double f) const {
  const double lf = j * ln_ratio(f, ref_frequency_hz);
  if (kind == Kind::Power) return std::exp(n * ln_ratio(q, ref_deviator_pa) + k * ln_ratio(s3, ref_confining_pa) + lf);
  const double qq = std::isfinite(q) && q > 0.0 ? q : ref_deviator_pa;
  const double ss = std::isfinite(s3) && s3 > 0.0 ? s3 : ref_confining_pa;
  const double x = qq / ss / M, xr = ref_deviator_pa / ref_confining_pa / M;
  if (!(x < 1.0)) return std::numeric_limits<double>::infinity();
  return std::exp(m * (ln_h(x) - ln_h(xr)) + lf);
}

std::string FactorModel::check() const {
  for (double v : {ref_deviator_pa, ref_confining_pa, ref_frequency_hz})
    if (!(v > 0.0) || !std::isfinite(v)) return "reference condition not positive";
  for (double v : {n, k, j})
    if (!std::isfinite(v)) return "exponent not finite";
  if (kind == Kind::StressRatio) {
    if (!(m >= 0.0) || !std::isfinite(m) || !(M > 0.0) || !std::isfinite(M)) return "stress-ratio m or M not usable";
    if (!(ref_deviator_pa / ref_confining_pa < M)) return "reference beyond the failure line (q_ref/s3_ref >= M)";
  }
  return "";
}

const char* kind_name(FactorModel::Kind k) { return k == FactorModel::Kind::StressRatio ? "stress-ratio" : "power"; }

bool parse_kind(const std::string& name, FactorModel::Kind& out) {
  if (name == "power") out = FactorModel::Kind::Power;
  else if (name == "stress-ratio") out = FactorModel::Kind::StressRatio;
  else return false;
  return true;
}

double frequency_from_speed(double speed_kmh, double cycle_length_m) {
  return speed_kmh > 0.0 && cycle_length_m > 0.0 ? speed_kmh / 3.6 / cycle_length_m : 0.0;
}

}  // namespace ts::laws
