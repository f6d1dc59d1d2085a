// Regimes (offline/calibrate/regime): shakedown, ratcheting and collapse from closed-form
// curves, the collapse boundary, and collapsed series left out of the joint fit (and fitted on
// request), which otherwise drag the exponents.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/fit.hpp"
#include "calibrate/regime.hpp"
#include "calibrate/report.hpp"

using namespace ts::calibrate;

namespace {

// Strain curve eps(N) on 40 log-spaced N in [1, n_max], as mm of a 300 mm layer.
template <class F>
Series curve(F eps, double n_max, double s3, double q, double f) {
  Series s;
  s.label = "s3=" + std::to_string(s3) + " q=" + std::to_string(q) + " f=" + std::to_string(f);
  s.origin = "test";
  s.confining_kpa = s3;
  s.deviator_kpa = q;
  s.frequency_hz = f;
  for (int i = 0; i < 40; ++i) {
    const double n = std::pow(n_max, i / 39.0);
    s.n.push_back(n);
    s.y.push_back(300.0 * eps(n));
  }
  return s;
}

// The calibration_data CSV format (strain as a fraction of the 300 mm layer).
void write_csv(const std::string& path, const std::vector<Series>& data, const std::string& vci) {
  std::ofstream f(path);
  f << "source,confining_kPa,cyclic_deviator_max_kPa,frequency_Hz,vci_pct,quantity,cycles,value_fraction\n";
  for (const Series& s : data)
    for (std::size_t i = 0; i < s.n.size(); ++i)
      f << "synthetic," << s.confining_kpa << "," << s.deviator_kpa << "," << s.frequency_hz << "," << vci << ",axial_strain,"
        << std::setprecision(10) << s.n[i] << "," << s.y[i] / 300.0 << "\n";
}

}  // namespace

TEST_CASE("regimes from closed-form curves", "[calibrate][regime]") {
  const RegimeOptions ro;  // cut-off 0.29, shakedown below 5 % per last log-cycle
  // Hyperbolic eps = N / (50 + 10 N): from 1e4 to 1e5 it gains 0.1 (1/(1 + 5/N)) differences,
  // 0.1 x (1/(1 + 5e-5) - 1/(1 + 5e-4)) = 4.5e-5, 0.045 % of the final 0.1: shakedown.
  const Classified a = classify(curve([](double n) { return n / (50.0 + 10.0 * n); }, 1e5, 30, 230, 5), ro);
  CHECK(a.regime == Regime::Shakedown);
  CHECK(a.last_decade_gain == Approx(4.5e-4).epsilon(0.01));
  // Log-linear eps = 0.01 + 0.01 ln N: the last decade gains 0.01 ln 10 of 0.01 (1 + ln 1e5),
  // 18.1 %: ratcheting.
  const Classified b = classify(curve([](double n) { return 0.01 + 0.01 * std::log(n); }, 1e5, 30, 230, 20), ro);
  CHECK(b.regime == Regime::Ratcheting);
  CHECK(b.last_decade_gain == Approx(std::log(10.0) / (1.0 + std::log(1e5))).epsilon(1e-9));
  CHECK(b.n_failure == 0.0);
  // Collapse: 5 % at once, then accelerating to 30 % at N = 500 (eps = 0.05 + 0.25 (N/500)^2).
  const Classified c = classify(curve([](double n) { return 0.05 + 0.25 * (n / 500.0) * (n / 500.0); }, 500, 30, 230, 50), ro);
  CHECK(c.regime == Regime::Collapse);
  CHECK(c.max_strain == Approx(0.30).epsilon(1e-9));
  // First sample at or above 0.29: N >= 500 sqrt(0.96) = 489.9 on the grid 500^(i/39).
  CHECK(c.n_failure >= 489.8);
  CHECK(c.n_failure <= 500.0);
  // The boundary: no collapse at 5 and 20 Hz, collapse at 50 Hz, at one (s3', q).
  const std::vector<Series> d = {curve([](double) { return 0.1; }, 1e5, 30, 230, 5),
                                 curve([](double) { return 0.1; }, 1e5, 30, 230, 20),
                                 curve([](double) { return 0.1; }, 1e5, 30, 230, 50)};
  const auto line = collapse_boundary(d, {a, b, c});
  REQUIRE(line.size() == 1);
  CHECK_THAT(line[0], Catch::Contains("critical frequency between 20 and 50 Hz"));
}

TEST_CASE("a collapsing series is classified, left out, and reported; included on request", "[calibrate][regime]") {
  // Eight conditions from a known law, log law eps_ref = 0.01 + 0.004 ln N at the reference,
  // G = (q/230)^1.6 (s3/30)^-0.5 (f/15)^0.4, 0.2 % noise; plus one test at 60 Hz that collapses
  // (30 % strain by N = 400).
  std::vector<Series> data;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> z(0.0, 1.0);
  for (double q : {230.0, 300.0})
    for (double s3 : {30.0, 60.0})
      for (double f : {5.0, 20.0}) {
        const double G = std::pow(q / 230.0, 1.6) * std::pow(s3 / 30.0, -0.5) * std::pow(f / 15.0, 0.4);
        Series s = curve([&](double n) { return G * (0.01 + 0.004 * std::log(n)); }, 3e5, s3, q, f);
        for (double& y : s.y) y += 0.002 * s.y.back() * z(rng);
        data.push_back(s);
      }
  data.push_back(curve([](double n) { return 0.04 + 0.26 * std::pow(n / 400.0, 1.5); }, 400, 30, 230, 60));
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_regime";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string csv = (dir / "synthetic.csv").string();
  write_csv(csv, data, "");
  CampaignOptions co;
  co.csv_files = {csv};
  co.fit.ref = {230.0, 30.0, 15.0};
  co.law = "log";
  co.factors = "power";
  co.bootstrap = 0;
  co.per_condition = false;
  co.jackknife = false;
  const Campaign c = run_campaign(co, nullptr);
  REQUIRE(c.regimes.size() == 9);
  REQUIRE(c.settlement.size() == 8);  // the collapsed test is left out
  int collapsed = 0;
  for (const RegimeRow& r : c.regimes) {
    if (r.c.regime == Regime::Collapse) {
      ++collapsed;
      CHECK(r.frequency_hz == 60.0);
      CHECK(!r.fitted);
    } else {
      CHECK(r.fitted);
    }
  }
  CHECK(collapsed == 1);
  bool named = false;
  for (const std::string& l : c.collapse_boundary) named = named || l.find("between 20 and 60 Hz") != std::string::npos;
  CHECK(named);
  CHECK_THAT(record_json(c), Catch::Contains("\"regime\": \"collapse\"") && Catch::Contains("\"fitted\": false"));
  // Without the collapsed test the exponents come back within 2 % (noise 0.2 %); with it
  // (--include-collapse) the frequency exponent is pulled off by more than 10 %: why it is
  // left out by default.
  const Fit& clean = c.best();
  CHECK(clean.exponent[0] == Approx(1.6).epsilon(0.02));
  CHECK(clean.exponent[1] == Approx(-0.5).epsilon(0.02));
  CHECK(clean.exponent[2] == Approx(0.4).epsilon(0.02));
  co.include_collapse = true;
  const Campaign all = run_campaign(co, nullptr);
  CHECK(all.settlement.size() == 9);
  INFO("j with the collapsed test " << all.best().exponent[2]);
  CHECK(std::fabs(all.best().exponent[2] - 0.4) > 0.04);
}

TEST_CASE("fouled ballast (vci_pct > 0) is refused: there is no VCI factor", "[calibrate][regime]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_fouled";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string csv = (dir / "fouled.csv").string();
  std::vector<Series> d;
  for (double f : {5.0, 20.0}) d.push_back(curve([](double n) { return 0.01 + 0.004 * std::log(n); }, 1e5, 30, 230, f));
  write_csv(csv, d, "20");
  CampaignOptions co;
  co.csv_files = {csv};
  co.bootstrap = 0;
  CHECK_THROWS_WITH(run_campaign(co, nullptr), Catch::Contains("vci_pct = 20") && Catch::Contains("no VCI factor") &&
                                                   Catch::Contains("fouled.csv"));
  write_csv(csv, d, "0");  // VCI = 0 is fresh ballast: accepted
  CHECK_NOTHROW(run_campaign(co, nullptr));
}

TEST_CASE("regime classification of random curves against a direct reference", "[calibrate][regime]") {
  // Reference model of the documented rule, written independently: strain at N_end/10 by
  // linear interpolation in ln N over the points (constant beyond the ends); collapse iff any
  // strain >= the cut-off; else shakedown iff gain / final < rate. Random non-decreasing curves
  // of 5-40 points (sorted by N, as read_csv gives them) over 0.5-6 decades, some reaching the
  // cut-off, some settling early.
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const RegimeOptions ro;
  int seen[3] = {0, 0, 0};
  for (int trial = 0; trial < 500; ++trial) {
    const int m = 5 + static_cast<int>(u(rng) * 36.0);
    const double decades = 0.5 + 5.5 * u(rng), top = 0.02 + 0.33 * u(rng);
    std::vector<double> n, e;
    for (int i = 0; i < m; ++i) n.push_back(std::pow(10.0, decades * u(rng)));
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    double acc = 0.0;
    const double decay = u(rng) < 0.4 ? 12.0 : 0.0;  // some curves settle early (shakedown)
    for (std::size_t i = 0; i < n.size(); ++i) {
      acc += u(rng) * std::exp(-decay * static_cast<double>(i) / static_cast<double>(n.size()));
      e.push_back(acc);
    }
    for (double& x : e) x *= top / acc;
    Series s;
    s.n = n;
    for (double x : e) s.y.push_back(300.0 * x);
    // Reference.
    const double n_end = n.back(), target = n_end / 10.0;
    double at = e.front();
    if (target > n.front()) {
      for (std::size_t i = 1; i < n.size(); ++i)
        if (n[i] >= target) {
          const double t = (std::log(target) - std::log(n[i - 1])) / (std::log(n[i]) - std::log(n[i - 1]));
          at = e[i - 1] + t * (e[i] - e[i - 1]);
          break;
        }
    }
    const double span = std::log10(n_end / n.front());
    const double gain = span >= 1.0 ? e.back() - at : (span > 0.0 ? (e.back() - e.front()) / span : 0.0);
    const bool fails = *std::max_element(e.begin(), e.end()) >= ro.failure_strain;
    const Regime want = fails ? Regime::Collapse : (gain / e.back() < ro.shakedown_rate ? Regime::Shakedown : Regime::Ratcheting);
    const Classified got = classify(s, ro);
    INFO("trial " << trial << " points " << n.size() << " decades " << span);
    CHECK(got.regime == want);
    CHECK(got.last_decade_gain == Approx(gain / e.back()).margin(1e-12));
    ++seen[static_cast<int>(want)];
  }
  CHECK(seen[0] > 20);  // every regime drawn
  CHECK(seen[1] > 20);
  CHECK(seen[2] > 20);
}
