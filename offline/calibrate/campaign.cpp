#include "calibrate/campaign.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

namespace ts::calibrate {
namespace {

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

void rank(std::vector<Fit>& fits) {
  std::stable_sort(fits.begin(), fits.end(), [](const Fit& a, const Fit& b) { return a.aic < b.aic; });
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
  c.created_utc = utc_now();
#ifdef TRACKSETTLE_VERSION
  c.code_version = TRACKSETTLE_VERSION;
#endif
  if (opt.law != "auto") settlement_family(opt.law);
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
    std::vector<Series> s = read_results_db(opt.db, opt.runs);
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
  for (const Series& s : c.settlement) check_series(s, 3, opt.monotone_tolerance);
  for (const Series& s : c.breakage) check_series(s, 2, opt.monotone_tolerance);
  // Every family jointly.
  for (laws::Family f : settlement_families()) {
    FitOptions fo = opt.fit;
    fo.family = f;
    c.fits.push_back(fit_law(c.settlement, fo));
    if (log)
      log(std::string("fit ") + laws::info(f).name + ": " + c.fits.back().law.to_text() + ", AIC " +
          std::to_string(c.fits.back().aic));
  }
  rank(c.fits);
  c.chosen = 0;
  if (opt.law != "auto") {
    const laws::Family want = settlement_family(opt.law);
    for (std::size_t i = 0; i < c.fits.size(); ++i)
      if (c.fits[i].family == want) c.chosen = i;
  }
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
      fo.load_exponent = best.exponent[0];
      c.breakage_fits.push_back(fit_law(c.breakage, fo));
    }
    rank(c.breakage_fits);
  } else if ((opt.breakage == "hyperbolic" || opt.breakage == "log") && c.breakage.empty()) {
    throw DataError("--breakage " + opt.breakage + ": the inputs hold no breakage data (quantity breakage, bbi or "
                    "broken_bond_fraction)");
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace ts::calibrate
