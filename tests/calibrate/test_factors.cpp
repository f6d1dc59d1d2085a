// Factor families (offline/calibrate/fit): the stress-ratio family with a Mohr-Coulomb failure
// line recovered from synthetic data of that law and chosen over the power family by AIC (and
// the reverse on power-law data); the held-out checks of both on the Sun et al. (2016) curves.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/fit.hpp"
#include "calibrate/holdout.hpp"

using namespace ts::calibrate;
using ts::laws::Family;
using ts::laws::Law;

namespace {

constexpr double kM = 30.0;  // q_f/s3' = 2 sin(phi)/(1 - sin(phi)): phi = asin(30/32) = 69.6 deg

double h(double x) { return x / (1.0 - x); }

// 18 conditions, q in {100, 150, 230} kPa x s3' in {10, 20, 60} kPa x f in {10, 20} Hz
// (q/s3' from 1.7 to 23, up to 77 % of M), log law 4 + 2.5 ln N mm at the reference
// (230 kPa, 30 kPa, 15 Hz), 30 points each to 1e5, noise `sigma` x the curve's final value.
std::vector<Series> grid(bool stress_ratio_law, double sigma, std::uint64_t seed) {
  std::vector<Series> out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  const double eta_r = 230.0 / 30.0;
  for (double q : {100.0, 150.0, 230.0})
    for (double s3 : {10.0, 20.0, 60.0})
      for (double f : {10.0, 20.0}) {
        const double eta = q / s3;
        const double G = stress_ratio_law ? std::pow(h(eta / kM) / h(eta_r / kM), 0.8) * std::pow(f / 15.0, 0.4)
                                          : std::pow(q / 230.0, 1.6) * std::pow(s3 / 30.0, -0.5) * std::pow(f / 15.0, 0.4);
        Series s;
        s.label = "q=" + std::to_string(q) + " s3=" + std::to_string(s3) + " f=" + std::to_string(f);
        s.deviator_kpa = q;
        s.confining_kpa = s3;
        s.frequency_hz = f;
        const double top = G * (4.0 + 2.5 * std::log(1e5));
        for (int i = 0; i < 30; ++i) {
          const double n = std::pow(1e5, i / 29.0);
          s.n.push_back(n);
          s.y.push_back(G * (4.0 + 2.5 * std::log(n)) + sigma * top * z(rng));
        }
        out.push_back(s);
      }
  return out;
}

FitOptions opts(Factors f) {
  FitOptions o;
  o.family = Family::Log;
  o.factors = f;
  o.ref = {230.0, 30.0, 15.0};
  return o;
}

const std::string kSun = std::string(TRACKSETTLE_SOURCE_DIR) + "/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv";

}  // namespace

TEST_CASE("stress-ratio law: m, M (phi) and j recovered from synthetic data; AIC prefers it over power factors",
          "[calibrate][factors]") {
  const std::vector<Series> data = grid(true, 0.002, 21);
  const Fit sr = fit_law(data, opts(Factors::StressRatio));
  const Fit pw = fit_law(data, opts(Factors::Power));
  REQUIRE(sr.factors == Factors::StressRatio);
  REQUIRE(!sr.reference_fails);
  INFO("m " << sr.ratio_exponent << " M " << sr.failure_ratio << " j " << sr.exponent[2] << " phi " << sr.friction_angle_deg());
  // 2 %: the recovery criterion at low noise used for the power family (test_fit.cpp); noise
  // 0.2 % of each curve's final value.
  CHECK(sr.ratio_exponent == Approx(0.8).epsilon(0.02));
  CHECK(sr.failure_ratio == Approx(kM).epsilon(0.02));
  CHECK(sr.exponent[2] == Approx(0.4).epsilon(0.02));
  CHECK(sr.friction_angle_deg() == Approx(std::asin(kM / (kM + 2.0)) * 180.0 / std::acos(-1.0)).epsilon(0.005));
  CHECK(sr.law.p[0] == Approx(4.0).epsilon(0.02));
  CHECK(sr.law.p[1] == Approx(2.5).epsilon(0.02));
  // Local exponents at the reference: n = m / (1 - eta_r/M), k = -n.
  const double n_local = 0.8 / (1.0 - (230.0 / 30.0) / kM);
  CHECK(sr.exponent[0] == Approx(n_local).epsilon(0.03));
  CHECK(sr.exponent[1] == Approx(-sr.exponent[0]));
  // Same parameter count (law + 3 factor parameters), so AIC compares the fits' WSS; the
  // power family cannot bend near failure and loses by far more than 10 (a decisive margin).
  CHECK(sr.n_params == pw.n_params);
  CHECK(pw.aic - sr.aic > 10.0);
  // The power-law truth is recognised the other way round.
  const std::vector<Series> pdata = grid(false, 0.002, 22);
  const Fit sr2 = fit_law(pdata, opts(Factors::StressRatio)), pw2 = fit_law(pdata, opts(Factors::Power));
  CHECK(sr2.aic - pw2.aic > 10.0);
  // The prediction at a held-out condition near failure follows h(x): at q/s3' = 27 (x = 0.9)
  // G relative to the reference is (h(0.9)/h(eta_r/M))^0.8 (f at the reference).
  Series near;
  near.deviator_kpa = 270.0;
  near.confining_kpa = 10.0;
  near.frequency_hz = 15.0;
  CHECK(sr.factor(near) == Approx(std::pow(h(0.9) / h((230.0 / 30.0) / kM), 0.8)).epsilon(0.03));
  near.deviator_kpa = 310.0;  // q/s3' = 31 > M: the family predicts failure
  CHECK(std::isinf(sr.predict(near, 100.0)));
}

TEST_CASE("stress-ratio family with a stated friction angle; data beyond its failure line refused", "[calibrate][factors]") {
  const std::vector<Series> data = grid(true, 0.002, 23);
  FitOptions o = opts(Factors::StressRatio);
  o.friction_angle_deg = std::asin(kM / (kM + 2.0)) * 180.0 / std::acos(-1.0);  // the truth's phi
  const Fit f = fit_law(data, o);
  CHECK(!f.failure_ratio_free);
  CHECK(f.failure_ratio == Approx(kM).epsilon(1e-9));
  CHECK(f.ratio_exponent == Approx(0.8).epsilon(0.02));
  o.friction_angle_deg = 64.5;  // fresh ballast, Sweta & Hussaini (ballast_laws.md): M = 18.5 < 23 in the data
  CHECK_THROWS_WITH(fit_law(data, o), Catch::Contains("beyond the Mohr-Coulomb failure line"));
}

TEST_CASE("held out on Sun et al. (2016): factors beat one pooled curve, both families reported", "[calibrate][factors]") {
  // The 18 tests that did not collapse, hyperbolic law (the AIC choice). Measured (README):
  // leave one condition out, median final-value error 9.7 % (power), 21 % (stress ratio),
  // pooled 39 %; leave one stress level out 15 % / 28 %, pooled 40 %. No closed form exists
  // for a prediction error; the bars are what a user acts on: the power factors' median under
  // 20 % in both modes, and every family at least 1.3 x better than the pooled curve.
  ReadOptions ro;
  std::vector<Series> data;
  RegimeOptions reg;
  for (Series& s : read_csv(kSun, ro))
    if (classify(s, reg).regime != Regime::Collapse) data.push_back(std::move(s));
  REQUIRE(data.size() == 18);
  FitOptions o;
  o.family = Family::Hyperbolic;
  const Holdout h = holdout(data, o);
  REQUIRE(h.summary.size() == 4);
  for (const HoldoutSummary& s : h.summary) {
    INFO(s.mode << " " << s.factors << ": " << s.median_error << " pooled " << s.median_pooled_error);
    CHECK(s.series == 18);
    CHECK(s.median_error * 1.3 < s.median_pooled_error);
    if (s.factors == "power") CHECK(s.median_error < 0.20);
  }
}
