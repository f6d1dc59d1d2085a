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
//
// Second factor family, stress ratio with proximity to failure (Factors::StressRatio):
//   G_i = [h(eta_i / M) / h(eta_r / M)]^m (f_i/f_r)^j,   h(x) = x / (1 - x),   eta = q / sigma3'
// M = q_f / sigma3' is the failure stress ratio of a Mohr-Coulomb line through the origin
// (cohesionless ballast, triaxial compression): q_f = sigma3' 2 sin(phi) / (1 - sin(phi)), so
// phi = asin(M / (M + 2)). Far from failure G ~ (eta/eta_r)^m (a power law in the stress ratio);
// as eta -> M settlement grows without bound (Chai & Miura 2002 style q/q_f dependence). M is
// fitted (bounds 1.01-100 x the data's largest eta) unless a friction angle is stated. The law
// is fitted at an anchor (the data's geometric mean eta, f_r) and moved to the reference by the
// factor; when the reference lies beyond the fitted failure line (eta_r >= M) the family has no
// reference curve and is not stored.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "calibrate/data.hpp"
#include "laws/factors.hpp"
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

enum class Factors { Power, StressRatio };
const char* factors_name(Factors f);  // "power" (q, s3', f exponents), "stress-ratio"

struct FitOptions {
  laws::Family family = laws::Family::Log;
  Factors factors = Factors::Power;
  double friction_angle_deg = 0.0;   // > 0: M fixed from this phi (stress-ratio family), else fitted
  // -1 = decided from the data (>= 2 levels), 0 = fixed, 1 = fitted: refits of resampled data
  // (jackknife, bootstrap) keep the structure of the fit they resample.
  std::array<int, 3> force_free{-1, -1, -1};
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
  Factors factors = Factors::Power;
  laws::Law law;                          // at the reference condition
  // Power family: load n, confinement k, frequency j. Stress-ratio family: the local exponents
  // at the reference, n = d ln G / d ln q = m / (1 - eta_r/M), k = -n, and j (NaN when the
  // reference lies beyond failure).
  std::array<double, 3> exponent{};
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
  // Stress-ratio family (NaN for the power family): m, M = q_f/s3', the anchor eta of the fit.
  double ratio_exponent = std::nan(""), failure_ratio = std::nan(""), anchor_ratio = std::nan("");
  bool failure_ratio_free = false;
  bool reference_fails = false;           // eta_r >= M: no reference curve (not storable)
  laws::Law law_internal;                 // the fitted law: at the reference (power), at the anchor (stress ratio)
  double ln_factor_ref = 0.0;             // ln G of the reference relative to the internal law
  double friction_angle_deg() const;      // phi of M (stress-ratio family), else NaN
  std::vector<double> jk_std_error;       // leave-one-condition-out jackknife (empty: not computed)
  double jk_t975 = 0.0;                   // t(0.975, conditions - 1)
  std::string jk_note;                    // why the jackknife is missing or incomplete
  // The condition factor G of a series relative to the reference (to the anchor when the
  // reference fails), and the model value for it at cycles N (+inf beyond the failure line).
  double factor(const Series& s) const;
  double predict(const Series& s, double n) const;
  double ln_factor_internal(const Series& s) const;
};

// Why the stress-ratio family cannot be fitted to `data` (fewer than three levels of q/s3',
// two with a stated phi; a condition missing; data beyond a stated failure line), or empty.
std::string stress_ratio_unfit(const std::vector<Series>& data, const FitOptions& opt);

// A local refit from `start` (a Fit's theta), keeping opt.force_free (jackknife, bootstrap).
Fit refit(const std::vector<Series>& data, const FitOptions& opt, const std::vector<double>& start);

// Leave-one-condition-out jackknife of every fitted parameter (each condition left out in turn,
// refit locally from the optimum): fills fit.jk_std_error and fit.jk_t975, the interval
// theta +- t(0.975, g - 1) se_jk over g conditions. Unlike s^2 (J^T W J)^-1 it holds when the
// residuals within a condition are correlated (the runs test), since a condition is one draw.
// Needs three or more conditions; infinite where leaving one out loses a factor's levels.
void jackknife(const std::vector<Series>& data, const FitOptions& opt, Fit& fit);

// The fit's factors as the runtime evaluates them (runtime/laws/factors.hpp), SI units.
laws::FactorModel factor_model(const Fit& fit);

// Student t quantile at 0.975 for nu degrees of freedom.
double t975(double nu);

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
  bool by_condition = false;              // block bootstrap by condition (>= 5 conditions)
  int redrawn = 0;                        // block draws that lost a level of a fitted variable
  int failed_at_reference = 0;            // replicates putting the reference beyond failure
  std::string note;
};

// Bootstrap, `replicates` times, each refit locally from the optimum with the structure of
// `best`: with five or more conditions, a block bootstrap by condition (whole conditions drawn
// with replacement; a draw that loses a level of a fitted variable is drawn again), so the
// bands carry the exponents' uncertainty into the reference curve; with fewer, residuals
// resampled within each series. Each replicate's reference curve is also scaled by (1 + rho), so the band
// covers the parameter uncertainty and the scatter the model does not explain: rho is drawn
// from the conditions' data-to-model ratios when there are three or more conditions, else from
// the points' relative residuals where the model is >= 10 % of its top. n_max: grid's right end.
Bands bootstrap(const std::vector<Series>& data, const FitOptions& opt, const Fit& best, int replicates,
                double n_max, double limit);

}  // namespace ts::calibrate
