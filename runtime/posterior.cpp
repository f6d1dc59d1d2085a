#include "posterior.hpp"

#include <algorithm>
#include <cmath>

namespace ts::runtime {

double prior_sigma_ln(const std::array<laws::Law, 3>& curves) {
  double sum = 0.0;
  int n = 0;
  for (double N = 1e3; N <= 1e7 * 1.0001; N *= 10.0) {
    const double r = std::log(curves[2].value(N) / curves[0].value(N));
    if (std::isfinite(r) && r > 0.0) {
      sum += r;
      ++n;
    }
  }
  const double s = n > 0 ? sum / n / (2.0 * kZ90) : 0.0;
  return std::max(s, 0.01);
}

namespace {

constexpr int kGrid = 512;

// Log density in u = ln theta, up to a constant (the Jacobian d theta = theta du cancels the
// log-normal's 1/theta).
double log_density(double u, double sigma0, double a, double b) {
  const double t = std::exp(u);
  return -0.5 * u * u / (sigma0 * sigma0) - 0.5 * a * t * t + b * t;
}

}  // namespace

std::array<double, 3> theta_quantiles(double sigma0, double a, double b) {
  // The range holds the prior's +-8 sigma0 and the likelihood's theta_hat +- 8 sd; a first pass
  // finds where the density is within e^-40 of its peak, a second integrates there.
  double lo = -8.0 * sigma0, hi = 8.0 * sigma0;
  if (a > 0.0) {
    const double hat = b / a, sd = 1.0 / std::sqrt(a);
    if (hat + 8.0 * sd > 0.0) hi = std::max(hi, std::log(hat + 8.0 * sd));
    lo = std::min(lo, std::log(std::max(hat - 8.0 * sd, 1e-6)));
  }
  lo = std::max(lo, std::log(1e-6));
  hi = std::min(hi, std::log(1e6));
  std::array<double, kGrid> f;
  for (int pass = 0; pass < 2; ++pass) {
    const double du = (hi - lo) / (kGrid - 1);
    double peak = -INFINITY;
    for (int k = 0; k < kGrid; ++k) {
      f[static_cast<std::size_t>(k)] = log_density(lo + du * k, sigma0, a, b);
      peak = std::max(peak, f[static_cast<std::size_t>(k)]);
    }
    if (pass == 0) {
      int first = 0, last = kGrid - 1;
      while (first < kGrid - 1 && f[static_cast<std::size_t>(first)] < peak - 40.0) ++first;
      while (last > 0 && f[static_cast<std::size_t>(last)] < peak - 40.0) --last;
      const double nlo = lo + du * std::max(0, first - 1), nhi = lo + du * std::min(kGrid - 1, last + 1);
      lo = nlo;
      hi = nhi;
      continue;
    }
    // Trapezoid cumulative mass, quantiles by linear interpolation in u.
    std::array<double, kGrid> cdf;
    cdf[0] = 0.0;
    for (int k = 1; k < kGrid; ++k) {
      const std::size_t u = static_cast<std::size_t>(k);
      cdf[u] = cdf[u - 1] + 0.5 * (std::exp(f[u - 1] - peak) + std::exp(f[u] - peak));
    }
    const double total = cdf[kGrid - 1];
    std::array<double, 3> out{};
    const std::array<double, 3> q = {0.1, 0.5, 0.9};
    for (std::size_t j = 0; j < 3; ++j) {
      const double target = q[j] * total;
      const auto it = std::lower_bound(cdf.begin(), cdf.end(), target);
      const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - cdf.begin()));
      const double w = cdf[k] > cdf[k - 1] ? (target - cdf[k - 1]) / (cdf[k] - cdf[k - 1]) : 0.0;
      out[j] = std::exp(lo + du * (static_cast<double>(k - 1) + w));
    }
    return out;
  }
  return {1.0, 1.0, 1.0};  // not reached
}

void assimilate(Posterior& p, double sigma0, double forecast_mm, double y_mm, double sigma_mm) {
  const double w = 1.0 / (sigma_mm * sigma_mm);
  p.info_a += forecast_mm * forecast_mm * w;
  p.info_b += forecast_mm * y_mm * w;
  ++p.measurements;
  p.theta = theta_quantiles(sigma0, p.info_a, p.info_b);
}

}  // namespace ts::runtime
