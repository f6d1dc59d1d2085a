// What a segment learns from measured settlement: a posterior over its settlement scale factor
// theta, the truth being S = theta * s50(N_eq) (s50: the calibration's P50 curve, N_eq the
// segment's equivalent traffic). Prior: ln theta ~ Normal(0, sigma0^2), sigma0 from the
// calibration's P10-P90 spread. A measurement y with standard deviation sigma of a segment whose
// P50 forecast (theta = 1) is s is the likelihood y ~ Normal(theta s, sigma^2), linear in theta,
// so the data enter through two sums, A = sum s^2/sigma^2 and B = sum s y/sigma^2 (sufficient
// statistics): exact, two numbers per segment, no allocation.
//   p(theta | y) ~ LogNormal(theta; 0, sigma0) exp(-A theta^2 / 2 + B theta)
// Its P10/P50/P90 are integrated numerically on a fixed grid in u = ln theta (on the stack),
// once per accepted measurement, not per load count.
#pragma once

#include <array>
#include <cstdint>

#include "laws/laws.hpp"

namespace ts::runtime {

// z of the normal distribution's 90 % quantile: P10-P90 = +-1.2816 sigma.
inline constexpr double kZ90 = 1.2815515655446004;

struct Posterior {
  std::int32_t measurements = 0;  // assimilated since the prior was (re)set
  double info_a = 0.0;            // sum s^2 / sigma^2 (dimensionless)
  double info_b = 0.0;            // sum s y / sigma^2 (dimensionless)
  std::array<double, 3> theta{1.0, 1.0, 1.0};  // its P10, P50, P90 (derived from the sums)
  bool measured() const { return measurements > 0; }
};

// sigma0 of ln theta from the calibration's curves (P10, P50, P90): the mean over
// N = 1e3 ... 1e7 cycles of ln(s90 / s10) / (2 z90), at least 0.01.
double prior_sigma_ln(const std::array<laws::Law, 3>& curves);

// P10, P50, P90 of theta under the prior sigma0 and the sums A, B.
std::array<double, 3> theta_quantiles(double sigma0, double info_a, double info_b);

// Adds one measurement y_mm (standard deviation sigma_mm) of a segment whose P50 forecast at
// that time is forecast_mm, and updates the quantiles.
void assimilate(Posterior& p, double sigma0, double forecast_mm, double y_mm, double sigma_mm);

}  // namespace ts::runtime
