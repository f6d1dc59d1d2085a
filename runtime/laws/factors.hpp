// The condition factor of a calibration as the runtime evaluates it: settlement at conditions
// (q, sigma3', f) is G s(N) with s the stored reference curve and G = 1 at the reference.
//   power         G = (q/q_ref)^n (s3/s3_ref)^k (f/f_ref)^j
//   stress ratio  G = [h(eta/M) / h(eta_ref/M)]^m (f/f_ref)^j,  h(x) = x/(1-x),  eta = q/s3
//                 (M = q_f/s3' of a cohesionless Mohr-Coulomb line; offline/calibrate/fit.hpp)
// A variable not known to the caller (NaN) is taken at the reference (its factor is 1): the
// runtime knows the axle load (q) and the train speed (f), not the confinement of a segment.
// Plain C++, no allocation (evaluated per axle bin).
#pragma once

#include <cstdint>
#include <string>

namespace ts::laws {

struct FactorModel {
  enum class Kind : std::uint8_t { Power, StressRatio };
  Kind kind = Kind::Power;
  double ref_deviator_pa = 420e3;  // the calibration's reference condition
  double ref_confining_pa = 10e3;
  double ref_frequency_hz = 15.0;
  double n = 1.0, k = 0.0, j = 0.0;  // power family; j also for the stress-ratio family
  double m = 0.0, M = 0.0;           // stress-ratio family
  // G at (q, s3, f); +infinity beyond the failure line (eta >= M: the law predicts collapse).
  double factor(double q_pa, double s3_pa, double f_hz) const;
  // Empty when usable (finite, positive reference, eta_ref < M); else why not.
  std::string check() const;
};

// "power" / "stress-ratio" and back (parse returns false for anything else).
const char* kind_name(FactorModel::Kind k);
bool parse_kind(const std::string& name, FactorModel::Kind& out);

// Loading frequency of a train: one load cycle per `cycle_length_m` of track, f = v / L. Sun,
// Indraratna & Nimbalkar (2016) map their 5-60 Hz to about 40-400 km/h (ballast_laws.md,
// section 1 row 7 and section 3), i.e. L = 11.1 m/s / 5 Hz = 2.2 m to 111 m/s / 60 Hz = 1.85 m:
// about 2 m, the axle spacing of a bogie, one cycle per axle. 0 for speed <= 0.
double frequency_from_speed(double speed_kmh, double cycle_length_m);

}  // namespace ts::laws
