#include "calibrate/fit.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

namespace ts::calibrate {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A number for a message, 4 significant digits.
std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// ln(v / ref) for a condition factor; a condition not given (NaN) contributes no factor.
double log_ratio(double v, double ref) { return std::isfinite(v) && v > 0.0 ? std::log(v / ref) : 0.0; }

// ln h(x), h(x) = x / (1 - x): the proximity-to-failure term of the stress-ratio family.
double ln_h(double x) { return std::log(x) - std::log1p(-x); }

double stress_ratio(const Series& s) { return s.deviator_kpa / s.confining_kpa; }

// M = q_f / s3' of a cohesionless Mohr-Coulomb line in triaxial compression.
double failure_ratio_of(double phi_deg) {
  const double sn = std::sin(phi_deg * std::acos(-1.0) / 180.0);
  return 2.0 * sn / (1.0 - sn);
}

// One fitted parameter mapped from u in [0, 1]: linear or logarithmic between its bounds.
struct Param {
  std::string name;
  double lo, hi;
  bool log;
  double value(double u) const { return log ? lo * std::pow(hi / lo, u) : lo + (hi - lo) * u; }
  double dvalue_du(double p) const { return log ? p * std::log(hi / lo) : hi - lo; }
  double to_u(double p) const {
    const double u = log ? std::log(p / lo) / std::log(hi / lo) : (p - lo) / (hi - lo);
    return std::clamp(u, 0.0, 1.0);
  }
};

struct Problem {
  laws::Family family;
  bool breakage = false;
  bool ratio = false;                 // stress-ratio factors: e = (m, M, j)
  double eta_anchor = 1.0;
  std::vector<double> eta;            // q/s3' per point (stress-ratio family)
  int n_law = 0;
  std::vector<Param> params;          // law parameters, then free exponents
  std::array<int, 3> free_slot{-1, -1, -1};  // index in params of each free exponent
  std::array<double, 3> fixed{};      // value of each exponent when fixed
  // Points, flattened.
  std::vector<double> n, y, w;
  std::vector<std::array<double, 3>> L;  // ln(q/q_r), ln(s3/s3_r), ln(f/f_r)
  std::vector<int> series;
  int evaluations = 0;

  void unpack(const double* u, laws::Law& law, std::array<double, 3>& e, double* theta) const {
    law.family = family;
    law.p = {};
    for (std::size_t k = 0; k < params.size(); ++k) theta[k] = params[k].value(u[k]);
    for (int k = 0; k < n_law; ++k) law.p[static_cast<std::size_t>(k)] = theta[k];
    for (std::size_t c = 0; c < 3; ++c) e[c] = free_slot[c] >= 0 ? theta[free_slot[c]] : fixed[c];
  }

  // y-hat and d y-hat / d theta at point i.
  double model(std::size_t i, const laws::Law& law, const std::array<double, 3>& e, double* g) const {
    double dlnG[3] = {L[i][0], L[i][1], L[i][2]};  // d ln G / d e_c
    double lnG = e[0] * L[i][0] + e[1] * L[i][1] + e[2] * L[i][2];
    if (ratio) {
      const double M = e[1], x = eta[i] / M, xa = eta_anchor / M;
      dlnG[0] = ln_h(x) - ln_h(xa);
      dlnG[1] = e[0] * (1.0 / (M * (1.0 - xa)) - 1.0 / (M * (1.0 - x)));
      lnG = e[0] * dlnG[0] + e[2] * L[i][2];
    }
    const double G = std::exp(lnG);
    double pg[laws::kMaxParams];
    if (breakage) {
      const double m = G * n[i];
      const double v = law.value(m);
      if (g) {
        law.param_gradient(m, pg);
        for (int k = 0; k < n_law; ++k) g[k] = pg[k];
      }
      return v;
    }
    const double s = law.value(n[i]);
    const double v = G * s;
    if (g) {
      law.param_gradient(n[i], pg);
      for (int k = 0; k < n_law; ++k) g[k] = G * pg[k];
      for (std::size_t c = 0; c < 3; ++c)
        if (free_slot[c] >= 0) g[free_slot[c]] = v * dlnG[c];
    }
    return v;
  }

  double wss(const double* u, double* grad_u) {
    ++evaluations;
    laws::Law law;
    std::array<double, 3> e{};
    double theta[8], g[8], gt[8] = {};
    unpack(u, law, e, theta);
    const std::size_t k = params.size();
    double f = 0.0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double r = model(i, law, e, grad_u ? g : nullptr) - y[i];
      f += w[i] * r * r;
      if (grad_u)
        for (std::size_t j = 0; j < k; ++j) gt[j] += 2.0 * w[i] * r * g[j];
    }
    if (grad_u)
      for (std::size_t j = 0; j < k; ++j) grad_u[j] = gt[j] * params[j].dvalue_du(theta[j]);
    return std::isfinite(f) ? f : 1e300;
  }
};

double objective(unsigned, const double* u, double* grad, void* data) {
  return static_cast<Problem*>(data)->wss(u, grad);
}

bool spans_levels(const std::vector<Series>& data, double Series::*field) {
  std::set<double> levels;
  for (const Series& s : data) {
    if (!std::isfinite(s.*field)) return false;
    levels.insert(s.*field);
  }
  return levels.size() >= 2;
}

Problem make_problem(const std::vector<Series>& data, const FitOptions& opt) {
  Problem P;
  P.family = opt.family;
  const laws::FamilyInfo& fi = laws::info(opt.family);
  P.breakage = opt.family == laws::Family::BreakageHyperbolic || opt.family == laws::Family::BreakageLog;
  P.n_law = fi.n_params;
  double Y = 0.0, nmax = 1.0;
  for (const Series& s : data) {
    for (double v : s.y) Y = std::max(Y, v);
    for (double v : s.n) nmax = std::max(nmax, v);
  }
  if (!(Y > 0.0)) throw DataError("every value is zero: nothing to fit");
  using F = laws::Family;
  auto amp = [&](const char* nm) { return Param{nm, 1e-4 * Y, 1e3 * Y, true}; };
  switch (opt.family) {
    case F::Log:
    case F::BreakageLog:
      P.params = {amp(fi.param_names[0]), Param{fi.param_names[1], 1e-5 * Y, 1e3 * Y, true}};
      break;
    case F::Power:
      P.params = {amp("K1"), Param{"m", 0.02, 1.0, false}, Param{"K2", 1e-6 * Y / nmax, 1e3 * Y / nmax, true}};
      break;
    case F::Sato:
      P.params = {amp("gamma"), Param{"alpha", 1e-2 / nmax, 10.0, true},
                  Param{"beta", 1e-6 * Y / nmax, 1e3 * Y / nmax, true}};
      break;
    case F::Hyperbolic:
      P.params = {Param{"A", 1e-4 / Y, 1e3 * nmax / Y, true}, Param{"B", 1e-3 / Y, 1e4 / Y, true}};
      break;
    case F::BreakageHyperbolic:
      P.params = {amp("B_inf"), Param{"N_h", 1e-2, 1e3 * nmax, true}};
      break;
  }
  P.fixed = {opt.load_exponent, 0.0, 0.0};
  P.ratio = opt.factors == Factors::StressRatio && opt.fit_exponents && !P.breakage;
  if (P.ratio) {
    const std::string why = stress_ratio_unfit(data, opt);
    if (!why.empty()) throw DataError(why);
    double eta_max = 0.0, lsum = 0.0;
    for (const Series& s : data) {
      eta_max = std::max(eta_max, stress_ratio(s));
      lsum += std::log(stress_ratio(s));
    }
    P.eta_anchor = std::exp(lsum / static_cast<double>(data.size()));
    P.free_slot[0] = static_cast<int>(P.params.size());
    P.params.push_back(Param{"m_ratio", 0.0, 6.0, false});
    if (opt.friction_angle_deg > 0.0) {
      P.fixed[1] = failure_ratio_of(opt.friction_angle_deg);
    } else {
      P.free_slot[1] = static_cast<int>(P.params.size());
      P.params.push_back(Param{"M_failure", 1.01 * eta_max, 100.0 * eta_max, true});
    }
  }
  if (opt.fit_exponents && !P.breakage) {
    const std::array<double Series::*, 3> field = {&Series::deviator_kpa, &Series::confining_kpa, &Series::frequency_hz};
    const char* names[3] = {"n_load", "k_confinement", "j_frequency"};
    const double lo[3] = {0.0, -4.0, -4.0}, hi[3] = {6.0, 4.0, 4.0};
    for (std::size_t c = P.ratio ? 2 : 0; c < 3; ++c) {
      const int force = opt.force_free[c];
      if (force == 1 || (force < 0 && spans_levels(data, field[c]))) {
        P.free_slot[c] = static_cast<int>(P.params.size());
        P.params.push_back(Param{names[c], lo[c], hi[c], false});
      }
    }
  }
  const std::vector<double> w = log_n_weights(data);
  const Reference& R = opt.ref;
  for (std::size_t si = 0; si < data.size(); ++si) {
    const Series& s = data[si];
    const std::array<double, 3> l = {log_ratio(s.deviator_kpa, R.deviator_kpa),
                                     log_ratio(s.confining_kpa, R.confining_kpa),
                                     log_ratio(s.frequency_hz, R.frequency_hz)};
    for (std::size_t i = 0; i < s.n.size(); ++i) {
      P.n.push_back(s.n[i]);
      P.y.push_back(s.y[i]);
      P.L.push_back(l);
      P.eta.push_back(stress_ratio(s));
      P.series.push_back(static_cast<int>(si));
    }
  }
  P.w = w;
  return P;
}

// Local stage inside the bounds.
double local_fit(Problem& P, std::vector<double>& u, int evals, Local alg) {
  nlopt::opt loc(alg == Local::Lbfgs ? nlopt::LD_LBFGS : nlopt::LN_BOBYQA, static_cast<unsigned>(u.size()));
  loc.set_lower_bounds(std::vector<double>(u.size(), 0.0));
  loc.set_upper_bounds(std::vector<double>(u.size(), 1.0));
  loc.set_min_objective(objective, &P);
  loc.set_ftol_rel(1e-15);
  loc.set_xtol_rel(1e-12);
  loc.set_maxeval(evals);
  double f = P.wss(u.data(), nullptr);
  try {
    loc.optimize(u, f);
  } catch (const nlopt::roundoff_limited&) {
    // Converged as far as round-off allows: u holds the best point.
  } catch (const std::runtime_error&) {
    // L-BFGS can fail on a flat start; keep the best point it reached.
  }
  return P.wss(u.data(), nullptr);
}

// The fit's law and factors moved from the internal anchor to the reference (stress ratio).
void to_reference(Fit& out, const Problem& P) {
  out.law_internal = out.law;
  if (!P.ratio) return;
  const double m = out.exponent[0], M = out.exponent[1], j = out.exponent[2];
  out.ratio_exponent = m;
  out.failure_ratio = M;
  out.anchor_ratio = P.eta_anchor;
  out.failure_ratio_free = P.free_slot[1] >= 0;
  const double xr = out.ref.deviator_kpa / out.ref.confining_kpa / M;
  if (xr >= 1.0) {
    out.reference_fails = true;
    out.exponent = {kNaN, kNaN, j};
    return;
  }
  out.ln_factor_ref = m * (ln_h(xr) - ln_h(P.eta_anchor / M));
  out.law = out.law_internal.scaled(std::exp(out.ln_factor_ref));
  out.exponent = {m / (1.0 - xr), -m / (1.0 - xr), j};
}

Fit finish(const std::vector<Series>& data, const FitOptions& opt, Problem& P, const std::vector<double>& u) {
  Fit out;
  out.family = opt.family;
  out.breakage = P.breakage;
  out.ref = opt.ref;
  const std::size_t k = P.params.size();
  std::vector<double> theta(k);
  P.unpack(u.data(), out.law, out.exponent, theta.data());
  out.theta = theta;
  out.factors = P.ratio ? Factors::StressRatio : Factors::Power;
  for (const Param& p : P.params) out.names.push_back(p.name);
  for (std::size_t c = 0; c < 3; ++c) out.exponent_free[c] = P.free_slot[c] >= 0;
  for (double x : u) out.at_bound = out.at_bound || x <= 1e-9 || x >= 1.0 - 1e-9;
  const std::size_t n = P.n.size();
  out.n_points = static_cast<int>(n);
  out.n_params = static_cast<int>(k);
  Eigen::MatrixXd J(n, k);
  double g[8], wsum = 0.0, wy = 0.0;
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double yh = P.model(i, out.law, out.exponent, g);
    r[i] = P.y[i] - yh;
    const double sw = std::sqrt(P.w[i]);
    for (std::size_t j = 0; j < k; ++j) J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = sw * g[j];
    out.wss += P.w[i] * r[i] * r[i];
    wsum += P.w[i];
    wy += P.w[i] * P.y[i];
    out.max_abs_residual = std::max(out.max_abs_residual, std::fabs(r[i]));
  }
  const double ybar = wy / wsum;
  double tss = 0.0;
  for (std::size_t i = 0; i < n; ++i) tss += P.w[i] * (P.y[i] - ybar) * (P.y[i] - ybar);
  out.r2 = tss > 0.0 ? 1.0 - out.wss / tss : 0.0;
  const double dn = static_cast<double>(n), dk = static_cast<double>(k);
  out.rmse = std::sqrt(out.wss / wsum);
  const double ll = dn * std::log(std::max(out.wss / dn, 1e-300));
  out.aic = ll + 2.0 * dk;
  out.aicc = dn - dk - 1.0 > 0.0 ? out.aic + 2.0 * dk * (dk + 1.0) / (dn - dk - 1.0) : kInf;
  out.bic = ll + dk * std::log(dn);
  const double s2 = dn > dk ? out.wss / (dn - dk) : kInf;
  out.t975 = t975(dn - dk);
  const Eigen::MatrixXd A = J.transpose() * J;
  out.covariance = s2 * Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(A).pseudoInverse();
  for (std::size_t j = 0; j < k; ++j)
    out.std_error.push_back(std::sqrt(std::max(0.0, out.covariance(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)))));
  // Residual diagnostics per series: RMSE and the runs of residual signs in N order.
  double runs = 0.0, mu = 0.0, var = 0.0;
  for (std::size_t si = 0; si < data.size(); ++si) {
    double ss = 0.0, np = 0.0, nm = 0.0, cnt = 0.0, rs = 0.0;
    int last = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (P.series[i] != static_cast<int>(si)) continue;
      ss += r[i] * r[i];
      cnt += 1.0;
      const int sg = r[i] > 0.0 ? 1 : (r[i] < 0.0 ? -1 : 0);
      if (sg == 0) continue;
      (sg > 0 ? np : nm) += 1.0;
      if (sg != last) rs += 1.0;
      last = sg;
    }
    out.series_rmse.push_back(cnt > 0.0 ? std::sqrt(ss / cnt) : 0.0);
    const double m = np + nm;
    if (np > 0.0 && nm > 0.0 && m > 1.0) {
      const double e = 2.0 * np * nm / m + 1.0;
      runs += rs;
      mu += e;
      var += (e - 1.0) * (e - 2.0) / (m - 1.0);
    }
  }
  out.runs_z = var > 0.0 ? (runs - mu) / std::sqrt(var) : 0.0;
  out.evaluations = P.evaluations;
  to_reference(out, P);
  return out;
}

Fit fit_from(const std::vector<Series>& data, const FitOptions& opt, const std::vector<double>* start_theta) {
  if (data.empty()) throw DataError("no data to fit");
  Problem P = make_problem(data, opt);
  const std::size_t dim = P.params.size();
  std::vector<double> u(dim, 0.5);
  if (start_theta) {
    for (std::size_t j = 0; j < dim; ++j) u[j] = P.params[j].to_u((*start_theta)[j]);
  }
  if (opt.global != Global::None && !start_theta) {
    const auto alg = opt.global == Global::DirectL ? nlopt::GN_DIRECT_L : nlopt::GN_CRS2_LM;
    nlopt::opt glob(alg, static_cast<unsigned>(dim));
    if (opt.global == Global::Crs2) nlopt::srand(opt.seed);
    glob.set_lower_bounds(std::vector<double>(dim, 0.0));
    glob.set_upper_bounds(std::vector<double>(dim, 1.0));
    glob.set_min_objective(objective, &P);
    glob.set_maxeval(opt.global_evals > 0 ? opt.global_evals : 400 + 200 * static_cast<int>(dim));
    double f = 0.0;
    try {
      glob.optimize(u, f);
    } catch (const std::runtime_error&) {
      // NLopt throws on a forced stop or round-off; u holds its best point so far.
    }
  }
  local_fit(P, u, opt.local_evals, opt.local);
  return finish(data, opt, P, u);
}

// P10, P50, P90 of v (one sort; linear interpolation between order statistics, nearest one
// when a neighbour is infinite).
std::array<double, 3> p10_p50_p90(std::vector<double> v) {
  if (v.empty()) return {kNaN, kNaN, kNaN};
  std::sort(v.begin(), v.end());
  std::array<double, 3> out{};
  const double qs[3] = {0.10, 0.50, 0.90};
  for (int k = 0; k < 3; ++k) {
    const double h = qs[k] * static_cast<double>(v.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(v.size() - 1, lo + 1);
    out[static_cast<std::size_t>(k)] = std::isinf(v[hi]) || std::isinf(v[lo]) ? v[h - static_cast<double>(lo) < 0.5 ? lo : hi]
                                                                              : v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  }
  return out;
}

constexpr std::size_t kBlockConditions = 5;  // fewer conditions: residual bootstrap within series

// The options that refit resampled data with the structure of `best` (same free exponents).
FitOptions structure_of(const FitOptions& opt, const Fit& best) {
  FitOptions o = opt;
  o.factors = best.factors;
  for (std::size_t c = 0; c < 3; ++c) o.force_free[c] = best.exponent_free[c] ? 1 : 0;
  return o;
}

// Whether resampled data still identify every parameter `best` fitted.
bool same_structure(const std::vector<Series>& data, const FitOptions& opt, const Fit& best) {
  const std::array<double Series::*, 3> field = {&Series::deviator_kpa, &Series::confining_kpa, &Series::frequency_hz};
  if (best.factors == Factors::StressRatio)
    return stress_ratio_unfit(data, opt).empty() && (!best.exponent_free[2] || spans_levels(data, field[2]));
  for (std::size_t c = 0; c < 3; ++c)
    if (best.exponent_free[c] && !spans_levels(data, field[c])) return false;
  return true;
}

}  // namespace

// Student t quantile at 0.975 for nu degrees of freedom: Cornish-Fisher expansion about the
// normal quantile (Abramowitz & Stegun 26.7.5), within 1e-3 for nu >= 3.
double t975(double nu) {
  const double z = 1.959963985;
  if (!(nu >= 1.0)) return kInf;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4.0 * nu) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * nu * nu) +
         (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * nu * nu * nu);
}

const char* factors_name(Factors f) { return f == Factors::StressRatio ? "stress-ratio" : "power"; }

std::string stress_ratio_unfit(const std::vector<Series>& data, const FitOptions& opt) {
  std::set<double> levels;
  double eta_max = 0.0;
  for (const Series& s : data) {
    if (!(s.deviator_kpa > 0.0) || !(s.confining_kpa > 0.0))
      return "stress-ratio factors: " + s.label + " has no deviator or confining stress";
    levels.insert(stress_ratio(s));
    eta_max = std::max(eta_max, stress_ratio(s));
  }
  const bool stated = opt.friction_angle_deg > 0.0;
  const std::size_t need = stated ? 2 : 3;  // m (and M) from the levels' spread
  if (levels.size() < need)
    return "stress-ratio factors need " + std::to_string(need) + " or more levels of q/s3' (the data hold " +
           std::to_string(levels.size()) + ")";
  if (stated && eta_max >= failure_ratio_of(opt.friction_angle_deg))
    return "stress-ratio factors: the data reach q/s3' = " + g4(eta_max) +
           ", beyond the Mohr-Coulomb failure line of phi = " + g4(opt.friction_angle_deg) +
           " deg (q_f/s3' = " + g4(failure_ratio_of(opt.friction_angle_deg)) + ")";
  return "";
}

double Fit::friction_angle_deg() const {
  return std::isfinite(failure_ratio) ? std::asin(failure_ratio / (failure_ratio + 2.0)) * 180.0 / std::acos(-1.0) : kNaN;
}

double Fit::ln_factor_internal(const Series& s) const {
  if (factors == Factors::StressRatio) {
    const double M = failure_ratio, x = stress_ratio(s) / M;
    if (!(x < 1.0)) return kInf;  // beyond the failure line: the family predicts collapse
    return ratio_exponent * (ln_h(x) - ln_h(anchor_ratio / M)) + exponent[2] * log_ratio(s.frequency_hz, ref.frequency_hz);
  }
  return exponent[0] * log_ratio(s.deviator_kpa, ref.deviator_kpa) + exponent[1] * log_ratio(s.confining_kpa, ref.confining_kpa) +
         exponent[2] * log_ratio(s.frequency_hz, ref.frequency_hz);
}

double Fit::factor(const Series& s) const { return std::exp(ln_factor_internal(s) - ln_factor_ref); }

double Fit::predict(const Series& s, double n) const {
  const double G = std::exp(ln_factor_internal(s));
  return breakage ? law_internal.value(G * n) : G * law_internal.value(n);
}

laws::FactorModel factor_model(const Fit& fit) {
  laws::FactorModel f;
  f.ref_deviator_pa = 1e3 * fit.ref.deviator_kpa;
  f.ref_confining_pa = 1e3 * fit.ref.confining_kpa;
  f.ref_frequency_hz = fit.ref.frequency_hz;
  f.n = fit.exponent[0];
  f.k = fit.exponent[1];
  f.j = fit.exponent[2];
  if (fit.factors == Factors::StressRatio) {
    f.kind = laws::FactorModel::Kind::StressRatio;
    f.m = fit.ratio_exponent;
    f.M = fit.failure_ratio;
  }
  return f;
}

Fit refit(const std::vector<Series>& data, const FitOptions& opt, const std::vector<double>& start) {
  FitOptions o = opt;
  o.global = Global::None;
  return fit_from(data, o, &start);
}

std::vector<laws::Family> settlement_families() {
  return {laws::Family::Log, laws::Family::Power, laws::Family::Sato, laws::Family::Hyperbolic};
}

Fit fit_law(const std::vector<Series>& data, const FitOptions& opt) { return fit_from(data, opt, nullptr); }

Bands bootstrap(const std::vector<Series>& data, const FitOptions& opt, const Fit& best, int replicates, double n_max,
                double limit) {
  Bands b;
  b.limit = limit;
  b.replicates = replicates;
  b.law_p50 = best.law;
  const int grid = 61;
  for (int g = 0; g < grid; ++g) b.n.push_back(std::pow(std::max(n_max, 10.0), static_cast<double>(g) / (grid - 1)));
  if (replicates <= 0) {
    // No bootstrap: the band collapses onto the best fit (the record says so).
    for (double n : b.n) {
      const double v = best.law.value(n);
      b.p10.push_back(v);
      b.p50.push_back(v);
      b.p90.push_back(v);
    }
    b.law_p10 = b.law_p90 = best.law;
    b.n_limit_p10 = b.n_limit_p50 = b.n_limit_p90 = limit > 0.0 ? best.law.inverse(limit) : 0.0;
    return b;
  }
  std::mt19937_64 rng(opt.seed);
  // Residuals of the best fit per series, and the relative misfits rho the band draws from:
  // with three or more conditions, each condition's least-squares ratio of data to model
  // (rho_s = sum w y yh / sum w yh^2 - 1), i.e. the condition-to-condition scatter the factors
  // leave; with fewer, the points' relative residuals where the model is at least 10 % of the
  // curve's top (below that a relative residual says little).
  const std::vector<double> w = log_n_weights(data);
  std::vector<std::vector<double>> res(data.size());
  std::vector<double> rel, relw;
  std::size_t at = 0;
  const bool by_condition = data.size() >= 3;
  for (std::size_t si = 0; si < data.size(); ++si) {
    double top = 0.0, sy = 0.0, sh = 0.0, ws = 0.0;
    for (double n : data[si].n) top = std::max(top, best.predict(data[si], n));
    for (std::size_t i = 0; i < data[si].n.size(); ++i, ++at) {
      const double yh = best.predict(data[si], data[si].n[i]);
      res[si].push_back(data[si].y[i] - yh);
      sy += w[at] * data[si].y[i] * yh;
      sh += w[at] * yh * yh;
      ws += w[at];
      if (!by_condition && yh >= 0.1 * top && yh > 0.0) {
        rel.push_back((data[si].y[i] - yh) / yh);
        relw.push_back(w[at]);
      }
    }
    if (by_condition && sh > 0.0) {
      rel.push_back(sy / sh - 1.0);
      relw.push_back(ws);
    }
  }
  std::discrete_distribution<std::size_t> pick_rel(relw.begin(), relw.end());
  std::vector<std::vector<double>> curves(static_cast<std::size_t>(grid));
  std::vector<double> nlim;
  FitOptions lo = structure_of(opt, best);
  lo.global = Global::None;
  b.by_condition = data.size() >= kBlockConditions;
  std::uniform_int_distribution<std::size_t> pick_condition(0, data.size() - 1);
  std::vector<Series> boot = data;  // redrawn for each replicate
  for (int r = 0; r < replicates; ++r) {
    if (b.by_condition) {
      // Block bootstrap: whole conditions drawn with replacement, so the correlation of the
      // residuals within a condition stays in each block and the spread of the factors (and of
      // the reference curve they extrapolate to) is that between conditions.
      bool ok = false;
      for (int tries = 0; tries < 100 && !ok; ++tries) {
        for (Series& s : boot) s = data[pick_condition(rng)];
        ok = same_structure(boot, lo, best);
        if (!ok) ++b.redrawn;
      }
      if (!ok) continue;
    } else {
      for (std::size_t si = 0; si < data.size(); ++si) {
        std::uniform_int_distribution<std::size_t> pick(0, res[si].size() - 1);
        for (std::size_t i = 0; i < boot[si].n.size(); ++i)
          boot[si].y[i] = best.predict(data[si], data[si].n[i]) + res[si][pick(rng)];
      }
    }
    const Fit f = fit_from(boot, lo, &best.theta);
    b.theta_samples.push_back(f.theta);
    const double rho = rel.empty() ? 0.0 : std::max(-0.95, rel[pick_rel(rng)]);
    if (f.reference_fails) ++b.failed_at_reference;  // this replicate puts the reference beyond failure
    for (int g = 0; g < grid; ++g)
      curves[static_cast<std::size_t>(g)].push_back(f.reference_fails ? kInf : (1.0 + rho) * f.law.value(b.n[static_cast<std::size_t>(g)]));
    if (limit > 0.0) nlim.push_back(f.reference_fails ? 0.0 : f.law.inverse(limit / (1.0 + rho)));
  }
  b.replicates = static_cast<int>(b.theta_samples.size());
  for (int g = 0; g < grid; ++g) {
    const auto q = p10_p50_p90(curves[static_cast<std::size_t>(g)]);
    b.p10.push_back(q[0]);
    b.p50.push_back(q[1]);
    b.p90.push_back(q[2]);
  }
  for (std::size_t j = 0; j < best.theta.size(); ++j) {
    std::vector<double> col;
    for (const auto& t : b.theta_samples) col.push_back(t[j]);
    const auto q = p10_p50_p90(std::move(col));
    b.theta_p10.push_back(q[0]);
    b.theta_p50.push_back(q[1]);
    b.theta_p90.push_back(q[2]);
  }
  if (limit > 0.0) {
    const auto q = p10_p50_p90(std::move(nlim));
    b.n_limit_p10 = q[0];
    b.n_limit_p50 = q[1];
    b.n_limit_p90 = q[2];
  }
  // The runtime needs laws for the band edges: the family fitted to each percentile curve
  // (at the reference, so no factors), from the best law.
  auto fit_curve = [&](const std::vector<double>& y) {
    Series s;
    s.label = "band";
    s.deviator_kpa = opt.ref.deviator_kpa;
    s.confining_kpa = opt.ref.confining_kpa;
    s.frequency_hz = opt.ref.frequency_hz;
    s.n = b.n;
    s.y = y;
    FitOptions o = opt;
    o.fit_exponents = false;
    o.global = Global::None;
    o.factors = Factors::Power;
    std::vector<double> start(best.law.p.begin(), best.law.p.begin() + laws::info(best.family).n_params);
    return fit_from({s}, o, &start).law;
  };
  const auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (finite(b.p10) && finite(b.p90)) {
    b.law_p10 = fit_curve(b.p10);
    b.law_p90 = fit_curve(b.p90);
  } else {
    b.law_p10 = b.law_p90 = best.law;
    b.note = "more than 10 % of the replicates put the reference beyond the failure line: no P10/P90 law";
  }
  return b;
}

void jackknife(const std::vector<Series>& data, const FitOptions& opt, Fit& fit) {
  fit.jk_std_error.clear();
  fit.jk_note.clear();
  const std::size_t g = data.size();
  if (g < 3) {
    fit.jk_note = "fewer than three conditions: no jackknife";
    return;
  }
  const FitOptions lo = structure_of(opt, fit);
  std::vector<std::vector<double>> th;
  std::vector<Series> train;
  for (std::size_t h = 0; h < g; ++h) {
    train.clear();
    for (std::size_t i = 0; i < g; ++i)
      if (i != h) train.push_back(data[i]);
    if (!same_structure(train, lo, fit)) {
      fit.jk_note = "leaving out " + data[h].label + " leaves a fitted factor without its levels: interval not defined";
      fit.jk_std_error.assign(fit.theta.size(), kInf);
      fit.jk_t975 = t975(static_cast<double>(g - 1));
      return;
    }
    th.push_back(refit(train, lo, fit.theta).theta);
  }
  // Tukey's jackknife variance of a delete-one estimator: (g - 1)/g sum (theta_(i) - mean)^2.
  const double dg = static_cast<double>(g);
  for (std::size_t j = 0; j < fit.theta.size(); ++j) {
    double mean = 0.0, ss = 0.0;
    for (const auto& t : th) mean += t[j] / dg;
    for (const auto& t : th) ss += (t[j] - mean) * (t[j] - mean);
    fit.jk_std_error.push_back(std::sqrt((dg - 1.0) / dg * ss));
  }
  fit.jk_t975 = t975(dg - 1.0);
}

}  // namespace ts::calibrate
