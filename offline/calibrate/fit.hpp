// Weighted least-squares fits of the settlement and breakage laws (runtime/laws) with NLopt: a
// global stage inside physical bounds, then a local one with analytic gradients; parameter
// covariance from the Jacobian at the optimum; residual bootstrap for percentiles and for the
// P10/P50/P90 prediction bands the runtime uses.
//
// Model, series i at conditions (q_i, s3_i, f_i), reference (q_r, s3_r, f_r):
//   settlement  y = G_i s(N; p),   G_i = (q_i/q_r)^n (s3_i/s3_r)^k (f_i/f_r)^j
//   breakage    y = b(G_i N; p),   G_i = (q_i/q_r)^n with n from the settlement fit (the runtime
//                                  advances breakage on load-weighted cycles sum n F)
// An exponent is fitted when the data hold at least two levels of its variable, else fixed
// (n at FitOptions::load_exponent, k and j at 0). At the reference condition G = 1, so the law
// p is the reference curve.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "calibrate/data.hpp"
#include "laws/laws.hpp"

namespace ts::calibrate {

struct Reference {
  double deviator_kpa = 420.0;  // the seed paper's freight case (30 t axle)
  double confining_kpa = 10.0;  // TPSA lateral confinement
  double frequency_hz = 15.0;   // TPSA loading frequency
};

enum class Global { DirectL, Crs2, None };
// Local stage: L-BFGS with the analytic gradient (default), or derivative-free BOBYQA (the
// benchmark's peer, and a fallback where a gradient misleads).
enum class Local { Lbfgs, Bobyqa };

struct FitOptions {
  laws::Family family = laws::Family::Log;
  Reference ref;
  double load_exponent = 1.6;        // used when not fitted (Hettler 1984 prior, ballast_laws.md)
  bool fit_exponents = true;         // false: all exponents fixed (n at load_exponent, k = j = 0)
  Global global = Global::DirectL;
  Local local = Local::Lbfgs;
  int global_evals = 0;              // 0 = 400 + 200 x dimension
  int local_evals = 3000;
  std::uint64_t seed = 1;            // CRS2 and the bootstrap
};

struct Fit {
  laws::Family family = laws::Family::Log;
  laws::Law law;                          // at the reference condition
  std::array<double, 3> exponent{};       // load n, confinement k, frequency j
  std::array<bool, 3> exponent_free{};
  std::vector<std::string> names;         // fitted parameters: law's, then free exponents
  std::vector<double> theta;              // their values
  Eigen::MatrixXd covariance;             // of theta, s^2 (J^T W J)^-1
  std::vector<double> std_error;          // sqrt(diag)
  double t975 = 1.959964;                 // Student t quantile 0.975 at n - k dof: CI95 = theta +- t975 se
  int n_points = 0, n_params = 0;
  double wss = 0.0, rmse = 0.0, r2 = 0.0, aic = 0.0, aicc = 0.0, bic = 0.0;
  double max_abs_residual = 0.0;
  double runs_z = 0.0;                    // Wald-Wolfowitz runs test of residual signs, per series pooled
  std::vector<double> series_rmse;        // per series (unweighted)
  int evaluations = 0;
  bool at_bound = false;                  // a parameter ended on a bound (its CI is one-sided)
  bool breakage = false;
  Reference ref;
  // The condition factor G of a series and the model value for it at cycles N.
  double factor(const Series& s) const;
  double predict(const Series& s, double n) const;
};

// Fits one family. `data` must be all settlement or all breakage series that passed
// check_series. For breakage, `opt.load_exponent` is the settlement fit's n (not fitted).
Fit fit_law(const std::vector<Series>& data, const FitOptions& opt);

// Families in the order tried by --law auto; ranked afterwards by AIC.
std::vector<laws::Family> settlement_families();

struct Bands {
  std::vector<double> n;                  // log-spaced grid
  std::vector<double> p10, p50, p90;      // prediction band of S(N) at the reference
  laws::Law law_p10, law_p90;             // the family fitted to the P10 and P90 curves
  laws::Law law_p50;                      // the best fit (stored as the runtime's P50 law)
  std::vector<std::vector<double>> theta_samples;  // bootstrap parameter sets
  std::vector<double> theta_p10, theta_p50, theta_p90;  // their percentiles
  double limit = 0.0;                     // S_limit for N(S_limit)
  double n_limit_p10 = 0.0, n_limit_p50 = 0.0, n_limit_p90 = 0.0;  // +inf: never
  int replicates = 0;
};

// Residual bootstrap (residuals resampled within each series, refit locally from the optimum),
// `replicates` times. Each replicate's reference curve is also scaled by (1 + rho), so the band
// covers the parameter uncertainty and the scatter the model does not explain: rho is drawn
// from the conditions' data-to-model ratios when there are three or more conditions, else from
// the points' relative residuals where the model is >= 10 % of its top. n_max: grid's right end.
Bands bootstrap(const std::vector<Series>& data, const FitOptions& opt, const Fit& best, int replicates,
                double n_max, double limit);

}  // namespace ts::calibrate
