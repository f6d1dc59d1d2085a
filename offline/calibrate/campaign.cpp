#include "results/results_db.hpp"
#include "calibrate/campaign.hpp"

#include <algorithm>
#include <map>
#include <tuple>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <ctime>

namespace ts::calibrate {
namespace {

// A number for a message, 4 significant digits.
std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

void rank(std::vector<Fit>& fits) {
  std::stable_sort(fits.begin(), fits.end(), [](const Fit& a, const Fit& b) { return a.aic < b.aic; });
}

// No factor for fouling: fouled ballast (VCI > 0) fitted as fresh would be wrong, so refuse.
void refuse_fouled(const std::vector<Series>& all) {
  for (const Series& s : all)
    if (s.vci_pct > 0.0)
      throw DataError(s.origin + ": " + s.label + ": vci_pct = " + g4(s.vci_pct) +
                      " % (fouled ballast): the calibrator has no VCI factor and fits fresh ballast only; leave "
                      "fouled conditions out (--exclude VCI=) or calibrate them elsewhere");
}

// Classifies every settlement series; collapsed ones leave `settlement` unless included.
void classify_all(Campaign& c) {
  RegimeOptions ro = c.options.regime;
  ro.thickness_mm = c.options.read.thickness_mm;
  std::vector<Series> kept;
  std::vector<Classified> cls;
  for (Series& s : c.settlement) {
    RegimeRow r{s.label, s.confining_kpa, s.deviator_kpa, s.frequency_hz, classify(s, ro), true};
    cls.push_back(r.c);
    r.fitted = r.c.regime != Regime::Collapse || c.options.include_collapse;
    c.regimes.push_back(r);
  }
  c.collapse_boundary = collapse_boundary(c.settlement, cls);
  for (std::size_t i = 0; i < c.settlement.size(); ++i)
    if (c.regimes[i].fitted) kept.push_back(std::move(c.settlement[i]));
  c.settlement = std::move(kept);
}

std::vector<Factors> factor_families(const std::string& name) {
  if (name == "auto") return {Factors::Power, Factors::StressRatio};
  if (name == "power") return {Factors::Power};
  if (name == "stress-ratio") return {Factors::StressRatio};
  throw DataError("--factors " + name + ": expected auto, power or stress-ratio");
}

}  // namespace

laws::Family settlement_family(const std::string& name) {
  laws::Family f;
  if (!laws::parse_family(name, f) || f == laws::Family::BreakageHyperbolic || f == laws::Family::BreakageLog)
    throw DataError("--law " + name + ": expected auto, log, power, sato or hyperbolic");
  return f;
}

Campaign run_campaign(const CampaignOptions& opt, const std::function<void(const std::string&)>& log) {
  const auto t0 = std::chrono::steady_clock::now();
  Campaign c;
  c.options = opt;
  c.created_utc = results::utc_now();
#ifdef TRACKSETTLE_VERSION
  c.code_version = TRACKSETTLE_VERSION;
#endif
  if (opt.law != "auto") settlement_family(opt.law);
  const std::vector<Factors> factor_fams = factor_families(opt.factors);
  if (opt.breakage != "auto" && opt.breakage != "none" && opt.breakage != "hyperbolic" && opt.breakage != "log")
    throw DataError("--breakage " + opt.breakage + ": expected auto, hyperbolic, log or none");
  if (opt.csv_files.empty() && opt.db.empty()) throw DataError("no input: give --data FILE... and/or --db RESULTS.sqlite");
  if (!(opt.monotone_tolerance >= 0.0)) throw DataError("--monotone-tolerance must be >= 0");
  if (opt.bootstrap < 0) throw DataError("--bootstrap must be >= 0");
  std::vector<Series> all;
  ReadOptions ro = opt.read;
  ro.quantities.insert(ro.quantities.end(), {"breakage", "bbi"});
  for (const std::string& f : opt.csv_files) {
    std::vector<Series> s = read_csv(f, ro);
    if (s.empty()) throw DataError(f + ": no rows with a quantity to fit (looked for settlement_mm, axial_strain, breakage, bbi)");
    all.insert(all.end(), s.begin(), s.end());
  }
  if (!opt.db.empty()) {
    std::vector<Series> s = read_results_db(opt.db, opt.runs, opt.campaign_name);
    if (s.empty()) throw DataError(opt.db + ": no cycles in the selected runs");
    all.insert(all.end(), s.begin(), s.end());
  }
  for (Series& s : all) {
    const bool out = std::any_of(opt.exclude.begin(), opt.exclude.end(),
                                 [&](const std::string& e) { return s.label.find(e) != std::string::npos; });
    if (out) {
      c.skipped.push_back(s.label);
      continue;
    }
    (s.kind == Kind::Settlement ? c.settlement : c.breakage).push_back(std::move(s));
  }
  if (c.settlement.empty()) throw DataError("no settlement data left to fit");
  refuse_fouled(c.settlement);
  refuse_fouled(c.breakage);
  for (const Series& s : c.settlement) check_series(s, 3, opt.monotone_tolerance);
  for (const Series& s : c.breakage) check_series(s, 2, opt.monotone_tolerance);
  classify_all(c);
  if (c.settlement.empty())
    throw DataError("every settlement series collapsed (reached the failure strain " + g4(opt.regime.failure_strain) +
                    "): nothing to fit a settlement law to (--include-collapse fits them anyway)");
  c.hull = data_hull(c.settlement);
  c.extrapolation = c.hull.outside(opt.fit.ref.deviator_kpa, opt.fit.ref.confining_kpa, opt.fit.ref.frequency_hz);
  // Every law family with every factor family, jointly.
  for (Factors fac : factor_fams) {
    FitOptions fo = opt.fit;
    fo.factors = fac;
    if (fac == Factors::StressRatio) {
      const std::string why = opt.fit.fit_exponents ? stress_ratio_unfit(c.settlement, fo) : "--no-factors";
      if (!why.empty()) {
        if (factor_fams.size() == 1) throw DataError("--factors stress-ratio: " + why);
        c.notes.push_back("stress-ratio factors not fitted: " + why);
        continue;
      }
    }
    for (laws::Family f : settlement_families()) {
      fo.family = f;
      c.fits.push_back(fit_law(c.settlement, fo));
      if (opt.jackknife) jackknife(c.settlement, fo, c.fits.back());
      if (log)
        log(std::string("fit ") + laws::info(f).name + " x " + factors_name(fac) + " factors: " + c.fits.back().law.to_text() +
            ", AIC " + std::to_string(c.fits.back().aic));
    }
  }
  rank(c.fits);
  // The lowest AIC among the fits that have a reference curve (and match --law).
  bool found = false;
  for (std::size_t i = 0; i < c.fits.size() && !found; ++i) {
    const Fit& f = c.fits[i];
    if (opt.law != "auto" && f.family != settlement_family(opt.law)) continue;
    if (f.reference_fails) {
      c.notes.push_back(std::string(laws::info(f.family).name) + " x stress-ratio (rank " + std::to_string(i + 1) +
                        ") puts the reference q/s3' = " + g4(opt.fit.ref.deviator_kpa / opt.fit.ref.confining_kpa) +
                        " beyond its failure line M = " + g4(f.failure_ratio) + ": no reference curve, not chosen");
      continue;
    }
    c.chosen = i;
    found = true;
  }
  if (!found)
    throw DataError("no fitted family has a curve at the reference q = " + g4(opt.fit.ref.deviator_kpa) +
                    " kPa, s3' = " + g4(opt.fit.ref.confining_kpa) +
                    " kPa: it lies beyond the fitted failure line; give a reference inside the data (" + c.hull.describe() + ")");
  const Fit& best = c.fits[c.chosen];
  // Each condition on its own, at its own condition (the law is that test's curve).
  if (opt.per_condition) {
    for (std::size_t si = 0; si < c.settlement.size(); ++si) {
      const Series& s = c.settlement[si];
      ConditionFits cf;
      cf.series = si;
      for (laws::Family f : settlement_families()) {
        FitOptions fo = opt.fit;
        fo.family = f;
        fo.fit_exponents = false;
        fo.ref = {s.deviator_kpa, s.confining_kpa, s.frequency_hz};
        cf.fits.push_back(fit_law({s}, fo));
      }
      c.per_condition.push_back(std::move(cf));
    }
  }
  double nmax = opt.n_max;
  if (!(nmax > 0.0)) {
    nmax = 1e6;
    for (const Series& s : c.settlement) nmax = std::max(nmax, s.n.back());
  }
  FitOptions band_opt = opt.fit;
  band_opt.family = best.family;
  band_opt.factors = best.factors;
  c.bands = bootstrap(c.settlement, band_opt, best, opt.bootstrap, nmax, opt.limit_mm);
  if (log && opt.bootstrap > 0)
    log("bootstrap: " + std::to_string(opt.bootstrap) + " replicates of " + laws::info(best.family).name);
  if (opt.breakage != "none" && !c.breakage.empty()) {
    std::vector<laws::Family> fams;
    if (opt.breakage != "log") fams.push_back(laws::Family::BreakageHyperbolic);
    if (opt.breakage != "hyperbolic") fams.push_back(laws::Family::BreakageLog);
    for (laws::Family f : fams) {
      FitOptions fo = opt.fit;
      fo.family = f;
      fo.factors = Factors::Power;  // breakage cycles are load-weighted by (q/q_ref)^n in the runtime
      fo.load_exponent = best.exponent[0];
      c.breakage_fits.push_back(fit_law(c.breakage, fo));
    }
    rank(c.breakage_fits);
  } else if ((opt.breakage == "hyperbolic" || opt.breakage == "log") && c.breakage.empty()) {
    throw DataError("--breakage " + opt.breakage + ": the inputs hold no breakage data (quantity breakage, bbi or "
                    "broken_bond_fraction)");
  }
  if (opt.holdout) {
    FitOptions ho = opt.fit;
    ho.family = best.family;
    c.holdout = holdout(c.settlement, ho);
    if (log) log("held-out checks: " + std::to_string(c.holdout.rows.size()) + " predictions");
  }
  {
    std::map<std::tuple<double, double, double>, std::vector<double>> last;
    for (const Series& s : c.settlement)
      if (!s.y.empty()) last[{s.deviator_kpa, s.confining_kpa, s.frequency_hz}].push_back(s.y.back());
    double sum = 0.0;
    for (const auto& [cond, v] : last) {
      if (v.size() < 2) continue;
      double m = 0.0, q = 0.0;
      for (double y : v) m += y / static_cast<double>(v.size());
      for (double y : v) q += (y - m) * (y - m) / static_cast<double>(v.size() - 1);
      if (m > 0.0) {
        sum += std::sqrt(q) / m;
        ++c.replicate_conditions;
      }
    }
    c.replicate_spread = c.replicate_conditions > 0 ? sum / static_cast<double>(c.replicate_conditions) : std::nan("");
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace ts::calibrate
