#include "calibrate/fit.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

namespace ts::calibrate {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ln(v / ref) for a condition factor; a condition not given (NaN) contributes no factor.
double log_ratio(double v, double ref) { return std::isfinite(v) && v > 0.0 ? std::log(v / ref) : 0.0; }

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
    const double lnG = e[0] * L[i][0] + e[1] * L[i][1] + e[2] * L[i][2];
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
        if (free_slot[c] >= 0) g[free_slot[c]] = v * L[i][c];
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
  if (opt.fit_exponents && !P.breakage) {
    const std::array<double Series::*, 3> field = {&Series::deviator_kpa, &Series::confining_kpa, &Series::frequency_hz};
    const char* names[3] = {"n_load", "k_confinement", "j_frequency"};
    const double lo[3] = {0.0, -4.0, -4.0}, hi[3] = {6.0, 4.0, 4.0};
    for (std::size_t c = 0; c < 3; ++c) {
      if (spans_levels(data, field[c])) {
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

// Student t quantile at 0.975 for nu degrees of freedom: Cornish-Fisher expansion about the
// normal quantile (Abramowitz & Stegun 26.7.5), within 1e-3 for nu >= 3.
double t975(double nu) {
  const double z = 1.959963985;
  if (!(nu >= 1.0)) return kInf;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4.0 * nu) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * nu * nu) +
         (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * nu * nu * nu);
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

}  // namespace

double Fit::factor(const Series& s) const {
  return std::exp(exponent[0] * log_ratio(s.deviator_kpa, ref.deviator_kpa) +
                  exponent[1] * log_ratio(s.confining_kpa, ref.confining_kpa) +
                  exponent[2] * log_ratio(s.frequency_hz, ref.frequency_hz));
}

double Fit::predict(const Series& s, double n) const {
  const double G = factor(s);
  return breakage ? law.value(G * n) : G * law.value(n);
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
  FitOptions lo = opt;
  lo.global = Global::None;
  std::vector<Series> boot = data;  // its values are redrawn for each replicate
  for (int r = 0; r < replicates; ++r) {
    for (std::size_t si = 0; si < data.size(); ++si) {
      std::uniform_int_distribution<std::size_t> pick(0, res[si].size() - 1);
      for (std::size_t i = 0; i < boot[si].n.size(); ++i)
        boot[si].y[i] = best.predict(data[si], data[si].n[i]) + res[si][pick(rng)];
    }
    const Fit f = fit_from(boot, lo, &best.theta);
    b.theta_samples.push_back(f.theta);
    const double rho = rel.empty() ? 0.0 : std::max(-0.95, rel[pick_rel(rng)]);
    for (int g = 0; g < grid; ++g)
      curves[static_cast<std::size_t>(g)].push_back((1.0 + rho) * f.law.value(b.n[static_cast<std::size_t>(g)]));
    if (limit > 0.0) nlim.push_back(f.law.inverse(limit / (1.0 + rho)));
  }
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
    std::vector<double> start(best.theta.begin(), best.theta.begin() + laws::info(best.family).n_params);
    return fit_from({s}, o, &start).law;
  };
  b.law_p10 = fit_curve(b.p10);
  b.law_p90 = fit_curve(b.p90);
  return b;
}

}  // namespace ts::calibrate
