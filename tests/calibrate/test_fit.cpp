// Calibrator (offline/calibrate): parameter recovery from synthetic noisy data for every family,
// joint fits recovering the condition exponents, log-N weighting, bad data, bootstrap bands,
// leave-one-condition-out prediction on the Sun et al. (2016) curves, the results database and
// the record the runtime reads.
#include <catch2/catch.hpp>

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/data.hpp"
#include "calibrate/fit.hpp"
#include "calibrate/report.hpp"
#include "store.hpp"

using namespace ts::calibrate;
using ts::laws::Family;
using ts::laws::Law;

namespace {

// n_pts log-spaced cycles in [1, n_max]; y = F law(N) + noise, noise ~ N(0, (sigma x max y)^2).
Series synthetic(const Law& law, double factor, double sigma_rel, std::uint64_t seed, int n_pts = 60, double n_max = 1e5) {
  Series s;
  s.label = "synthetic";
  s.origin = "test";
  s.deviator_kpa = 420.0;
  s.confining_kpa = 10.0;
  s.frequency_hz = 15.0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  const double ymax = factor * law.value(n_max);
  for (int i = 0; i < n_pts; ++i) {
    const double n = std::pow(n_max, static_cast<double>(i) / (n_pts - 1));
    s.n.push_back(n);
    s.y.push_back(factor * law.value(n) + sigma_rel * ymax * z(rng));
  }
  return s;
}

FitOptions single(Family f) {
  FitOptions o;
  o.family = f;
  o.fit_exponents = false;
  return o;
}

std::vector<Law> truth() {
  return {{Family::Log, {4.0, 2.5, 0.0}},          // S = 4 + 2.5 ln N mm (Indraratna-type)
          {Family::Power, {3.0, 0.22, 4e-5}},      // generalised Shenton
          {Family::Sato, {12.0, 2e-3, 6e-5}},      // Sato: compaction over ~500 cycles, then creep
          {Family::Hyperbolic, {20.0, 0.05, 0.0}}};  // limit 20 mm
}

const std::string kSun = std::string(TRACKSETTLE_SOURCE_DIR) + "/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv";

}  // namespace

TEST_CASE("each family recovers its parameters from synthetic data within 2 % at low noise", "[calibrate]") {
  for (const Law& t : truth()) {
    INFO(ts::laws::info(t.family).name);
    // Noise 0.1 % of the curve's maximum, 60 points over five decades.
    const Fit f = fit_law({synthetic(t, 1.0, 0.001, 7)}, single(t.family));
    for (int k = 0; k < ts::laws::info(t.family).n_params; ++k) {
      INFO("parameter " << ts::laws::info(t.family).param_names[k] << " = " << f.law.p[k]);
      CHECK(f.law.p[k] == Approx(t.p[k]).epsilon(0.02));
    }
  }
}

TEST_CASE("at higher noise the truth lies inside the reported 95 % confidence interval", "[calibrate]") {
  // 2 % noise; the interval is theta +- t(0.975, n-k) se from the Jacobian covariance. A 95 %
  // interval misses 1 time in 20 by construction, so this counts over 10 seeds x 4 families
  // (100 parameter checks): misses ~ Binomial(100, 0.05), mean 5, sd 2.2. More than 11 (a 0.5 %
  // tail) means the covariance is too small; none at all would mean it is far too large.
  int misses = 0, checks = 0;
  for (const Law& t : truth()) {
    for (std::uint64_t seed = 11; seed <= 20; ++seed) {
      const Fit f = fit_law({synthetic(t, 1.0, 0.02, seed)}, single(t.family));
      for (int k = 0; k < ts::laws::info(t.family).n_params; ++k) {
        const std::size_t j = static_cast<std::size_t>(k);
        ++checks;
        if (std::fabs(f.theta[j] - t.p[k]) > f.t975 * f.std_error[j]) ++misses;
      }
    }
  }
  CHECK(checks == 100);
  CHECK(misses <= 11);
  CHECK(misses >= 1);
}

TEST_CASE("joint fit recovers load, confinement and frequency exponents", "[calibrate]") {
  // Log law at the reference, conditions on a 3 x 2 x 2 grid, G = (q/420)^1.6 (s3/10)^-0.5 (f/15)^0.4.
  const Law t{Family::Log, {4.0, 2.5, 0.0}};
  std::vector<Series> data;
  std::uint64_t seed = 100;
  for (double q : {230.0, 300.0, 370.0})
    for (double s3 : {10.0, 30.0})
      for (double fr : {10.0, 20.0}) {
        const double G = std::pow(q / 420.0, 1.6) * std::pow(s3 / 10.0, -0.5) * std::pow(fr / 15.0, 0.4);
        Series s = synthetic(t, G, 0.002, ++seed, 30);
        s.deviator_kpa = q;
        s.confining_kpa = s3;
        s.frequency_hz = fr;
        data.push_back(s);
      }
  FitOptions o;
  o.family = Family::Log;
  const Fit f = fit_law(data, o);
  // 2 %: the recovery criterion at low noise (here 0.2 % of each curve's maximum).
  CHECK(f.exponent_free[0]);
  CHECK(f.exponent_free[1]);
  CHECK(f.exponent_free[2]);
  CHECK(f.exponent[0] == Approx(1.6).epsilon(0.02));
  CHECK(f.exponent[1] == Approx(-0.5).epsilon(0.02));
  CHECK(f.exponent[2] == Approx(0.4).epsilon(0.02));
  CHECK(f.law.p[0] == Approx(4.0).epsilon(0.02));
  CHECK(f.law.p[1] == Approx(2.5).epsilon(0.02));
}

TEST_CASE("weights are even in ln N: a curve sampled every cycle is not won by its last decade", "[calibrate]") {
  Series s;
  for (int n = 1; n <= 10000; ++n) {
    s.n.push_back(n);
    s.y.push_back(1.0);
  }
  const std::vector<double> w = log_n_weights({s});
  double d2 = 0.0, d4 = 0.0, total = 0.0;  // weight in (10, 100] and in (1000, 10000]
  for (std::size_t i = 0; i < w.size(); ++i) {
    total += w[i];
    if (s.n[i] > 10 && s.n[i] <= 100) d2 += w[i];
    if (s.n[i] > 1000) d4 += w[i];
  }
  CHECK(total == Approx(10000.0).epsilon(1e-12));  // scaled to the point count
  // Trapezoid weights w_i = (ln n_(i+1) - ln n_(i-1)) / 2 telescope: points a..b hold
  // (ln(b+1) + ln b - ln a - ln(a-1)) / 2 of the total ln 10^4 (the last point has no right
  // half). So each decade gets about 1/4, whatever its point count (90 vs 9,000 points here).
  const double L = std::log(1e4);
  CHECK(d2 / total == Approx(0.5 * (std::log(101.0) + std::log(100.0) - std::log(11.0) - std::log(10.0)) / L).epsilon(1e-9));
  CHECK(d4 / total == Approx(0.5 * (2.0 * std::log(10000.0) - std::log(1001.0) - std::log(1000.0)) / L).epsilon(1e-9));
  // And so about a quarter each: the exact shares above differ from 1/4 by the half intervals at
  // the decade edges, 1.9 % for the coarsest decade (ln(101 x 100 / 11 / 10) / 2 vs ln 10).
  CHECK(d2 / total == Approx(0.25).epsilon(0.02));
  CHECK(d4 / total == Approx(0.25).epsilon(0.02));
}

TEST_CASE("bad data gets a clear error", "[calibrate]") {
  const Law t{Family::Log, {4.0, 2.5, 0.0}};
  Series ok = synthetic(t, 1.0, 0.0, 1, 20);
  ok.label = "cond";
  CHECK_NOTHROW(check_series(ok, 3, 0.05));
  Series s = ok;
  s.y[3] = std::nan("");
  CHECK_THROWS_WITH(check_series(s, 3, 0.05), Catch::Contains("NaN"));
  s = ok;
  s.n[0] = 0.0;
  CHECK_THROWS_WITH(check_series(s, 3, 0.05), Catch::Contains("must be > 0"));
  s = ok;
  s.n.resize(3);
  s.y.resize(3);
  CHECK_THROWS_WITH(check_series(s, 3, 0.05), Catch::Contains("fewer than parameters"));
  s = ok;
  s.y[15] = 0.5 * s.y[14];  // a drop of far more than 5 % of the range
  CHECK_THROWS_WITH(check_series(s, 3, 0.05), Catch::Contains("not monotone"));
  s = ok;
  s.y[0] = -1.0;
  CHECK_THROWS_WITH(check_series(s, 3, 0.05), Catch::Contains("negative"));
}

TEST_CASE("reader: the Sun et al. (2016) file is read condition by condition, strain to mm", "[calibrate]") {
  ReadOptions ro;
  const std::vector<Series> s = read_csv(kSun, ro);
  // 21 axial-strain conditions (three confinements, two deviator stresses, 5-60 Hz).
  REQUIRE(s.size() == 21);
  for (const Series& x : s) {
    CHECK(x.quantity == "axial_strain");
    CHECK(std::is_sorted(x.n.begin(), x.n.end()));
    CHECK_NOTHROW(check_series(x, 3, 0.05));
  }
  // First row of the file: s3 = 10 kPa, q = 230 kPa, 10 Hz, N = 1, strain 0.01228 -> 3.684 mm over 300 mm.
  CHECK(s[0].confining_kpa == 10.0);
  CHECK(s[0].n.front() == 1.0);
  CHECK(s[0].y.front() == Approx(0.01228 * 300.0).epsilon(1e-12));
}

TEST_CASE("leave one condition out: the joint fit predicts a condition it was not given", "[calibrate]") {
  // Each of the 14 Sun et al. (2016) conditions at 5-30 Hz (above 30 Hz the tests collapse, the
  // plastic-collapse regime of the paper, which no factor model covers) is held out in turn; the
  // hyperbolic joint fit on the other 13, with its load, confinement and frequency factors,
  // predicts it. Measured (this data, this law): held-out RMSE 6-31 % of the curve's final
  // value, median 14 %; worst at the edges of the design (s3 = 10 kPa, q = 370 kPa), where it
  // extrapolates. There is no closed form for a prediction error, so the bars are set from what
  // a user can act on, above the measured values: every condition under 35 % (a third of the
  // settlement), the median under 20 %, and, the real test, in total the factors beat a pooled
  // fit that ignores the conditions (one curve for all) by 2x in RMSE (measured 2.5x).
  ReadOptions ro;
  std::vector<Series> all;
  for (Series& s : read_csv(kSun, ro))
    if (s.frequency_hz <= 30.0) all.push_back(std::move(s));
  REQUIRE(all.size() == 14);
  std::vector<double> ratio;
  double ss_fact = 0.0, ss_pool = 0.0;
  for (std::size_t h = 0; h < all.size(); ++h) {
    std::vector<Series> train;
    for (std::size_t i = 0; i < all.size(); ++i)
      if (i != h) train.push_back(all[i]);
    FitOptions o;
    o.family = Family::Hyperbolic;
    const Fit f = fit_law(train, o);
    FitOptions po = o;
    po.fit_exponents = false;
    po.load_exponent = 0.0;  // G = 1 for every condition
    const Fit pooled = fit_law(train, po);
    const Series& held = all[h];
    double ss = 0.0;
    for (std::size_t i = 0; i < held.n.size(); ++i) {
      ss += std::pow(f.predict(held, held.n[i]) - held.y[i], 2);
      ss_pool += std::pow(pooled.predict(held, held.n[i]) - held.y[i], 2);
    }
    ss_fact += ss;
    const double rmse = std::sqrt(ss / static_cast<double>(held.n.size()));
    ratio.push_back(rmse / held.y.back());
    INFO(held.label << ": held-out RMSE " << rmse << " mm, final " << held.y.back() << " mm, training RMSE " << f.rmse);
    CHECK(ratio.back() < 0.35);
  }
  std::sort(ratio.begin(), ratio.end());
  INFO("median ratio " << ratio[ratio.size() / 2] << ", factor/pooled RMSE " << std::sqrt(ss_fact / ss_pool));
  CHECK(ratio[ratio.size() / 2] < 0.20);
  CHECK(std::sqrt(ss_fact / ss_pool) < 0.5);
}

TEST_CASE("bootstrap bands are ordered and cover about 80 % of the data between P10 and P90", "[calibrate]") {
  const Law t{Family::Sato, {12.0, 2e-3, 6e-5}};
  // Multiplicative scatter of 5 % (the band model), 80 points.
  Series s = synthetic(t, 1.0, 0.0, 1, 80);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> z(0.0, 0.05);
  for (double& y : s.y) y *= 1.0 + z(rng);
  FitOptions o = single(Family::Sato);
  const Fit f = fit_law({s}, o);
  const Bands b = bootstrap({s}, o, f, 200, 1e5, 15.0);
  for (std::size_t i = 0; i < b.n.size(); ++i) {
    CHECK(b.p10[i] <= b.p50[i]);
    CHECK(b.p50[i] <= b.p90[i]);
  }
  int inside = 0;
  for (std::size_t i = 0; i < s.n.size(); ++i) {
    if (s.y[i] >= b.law_p10.value(s.n[i]) && s.y[i] <= b.law_p90.value(s.n[i])) ++inside;
  }
  // Binomial(80, 0.8): sd 3.6 points; 0.65-0.95 is more than 3 sd either way.
  const double cover = static_cast<double>(inside) / static_cast<double>(s.n.size());
  INFO("coverage " << cover);
  CHECK(cover > 0.65);
  CHECK(cover < 0.95);
  CHECK(b.n_limit_p10 <= b.n_limit_p50);
  CHECK(b.n_limit_p50 <= b.n_limit_p90);
  // The median of N(15 mm) lies near the best fit's N(15 mm). Its spread: at 15 mm the curve is
  // in its linear stage, d ln S / d ln N = beta N / S = 0.2, so 5 % scatter in S is 25 % in N;
  // the median of 200 replicates has a standard error of 1.25 x 25 % / sqrt(200) = 2.2 %. 20 %
  // (nine standard errors) catches a biased band, not the sampling.
  CHECK(b.n_limit_p50 == Approx(f.law.inverse(15.0)).epsilon(0.2));
}

TEST_CASE("results database: runs and cycles are read, settlement and breakage fitted, the record stored", "[calibrate]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string results = (dir / "results.sqlite").string(), rt = (dir / "runtime.sqlite").string();
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(results.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db,
                       "CREATE TABLE runs(run_id TEXT PRIMARY KEY, deviator_kpa REAL, confining_kpa REAL, frequency_hz REAL);"
                       "CREATE TABLE cycles(run_id TEXT, cycle INTEGER, settlement_mm REAL, broken_bond_fraction REAL);"
                       "INSERT INTO runs VALUES('a', 420, 10, 15), ('b', 300, 10, 15);",
                       nullptr, nullptr, nullptr) == SQLITE_OK);
  // Run a at the reference, run b at 300 kPa with the load factor (300/420)^1.6 on settlement and
  // on breakage cycles: S = G (2 + 1.5 ln N), B = 0.1 G N / (2000 + G N).
  for (const auto& [run, q] : {std::pair<const char*, double>{"a", 420.0}, {"b", 300.0}}) {
    const double G = std::pow(q / 420.0, 1.6);
    for (int i = 0; i <= 40; ++i) {
      const double n = i == 0 ? 0.0 : std::round(std::pow(1e5, i / 40.0));
      const double s = n > 0 ? G * (2.0 + 1.5 * std::log(n)) : 0.0;
      const double b = 0.1 * G * n / (2000.0 + G * n);
      const std::string sql = "INSERT INTO cycles VALUES('" + std::string(run) + "', " + std::to_string(static_cast<long long>(n)) +
                              ", " + std::to_string(s) + ", " + std::to_string(b) + ");";
      REQUIRE(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
    }
  }
  sqlite3_close(db);
  CampaignOptions co;
  co.db = results;
  co.bootstrap = 20;
  co.per_condition = false;
  Campaign c = run_campaign(co, nullptr);
  // The data are exact but written with std::to_string (6 decimals): 5e-8 relative on settlement,
  // but 1e-6 absolute on breakage values of 5e-5 at N = 1, which weighs on N_h: 1 % for the
  // settlement law and exponent and B_inf, 2 % for N_h.
  REQUIRE(c.settlement.size() == 2);
  REQUIRE(c.breakage.size() == 2);
  CHECK(c.best().family == Family::Log);  // the data are exactly log-linear
  CHECK(c.best().exponent[0] == Approx(1.6).epsilon(0.01));
  CHECK(c.best().law.p[0] == Approx(2.0).epsilon(0.01));
  CHECK(c.best().law.p[1] == Approx(1.5).epsilon(0.01));
  REQUIRE(!c.breakage_fits.empty());
  CHECK(c.breakage_fits.front().family == Family::BreakageHyperbolic);
  CHECK(c.breakage_fits.front().law.p[0] == Approx(0.1).epsilon(0.01));
  CHECK(c.breakage_fits.front().law.p[1] == Approx(2000.0).epsilon(0.02));
  // Stored twice: two rows, the runtime reads the newest, with the fitted P50 law and exponent.
  const std::int64_t id1 = store_calibration(c, rt);
  const std::int64_t id2 = store_calibration(c, rt);
  CHECK(id2 == id1 + 1);
  ts::runtime::Store store(rt);
  const ts::runtime::Calibration cal = store.load_calibration(0);
  CHECK(cal.id == id2);
  CHECK(cal.settlement[1].family == Family::Log);
  CHECK(cal.settlement[1].p[0] == c.best().law.p[0]);
  CHECK(cal.load_exponent == c.best().exponent[0]);
  CHECK(cal.has_breakage);
  CHECK(cal.breakage.family == Family::BreakageHyperbolic);
  // Unknown run: a clear error.
  co.runs = {"zzz"};
  CHECK_THROWS_WITH(run_campaign(co, nullptr), Catch::Contains("no run \"zzz\""));
}

TEST_CASE("L-BFGS with the analytic gradient and derivative-free BOBYQA reach the same joint optimum", "[calibrate]") {
  // The joint objective's gradient (law parameters through runtime/laws, exponents through
  // d y / d e = y ln(x / x_ref)) is checked end to end: a wrong gradient stops L-BFGS elsewhere.
  ReadOptions ro;
  std::vector<Series> data;
  for (Series& s : read_csv(kSun, ro))
    if (s.frequency_hz <= 30.0) data.push_back(std::move(s));
  for (Family fam : settlement_families()) {
    INFO(ts::laws::info(fam).name);
    FitOptions a;
    a.family = fam;
    FitOptions b = a;
    b.local = Local::Bobyqa;
    b.local_evals = 20000;
    const Fit fa = fit_law(data, a), fb = fit_law(data, b);
    // Same minimum to 1e-6 of the objective; exponents to 1e-3 (the valley is flat along them).
    CHECK(fa.wss == Approx(fb.wss).epsilon(1e-6));
    for (std::size_t c = 0; c < 3; ++c) CHECK(fa.exponent[c] == Approx(fb.exponent[c]).epsilon(1e-3).margin(1e-4));
  }
}
