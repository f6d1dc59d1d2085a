// Intervals that respect correlated residuals (offline/calibrate/fit): when conditions scatter
// around the factor model as a whole (each curve offset by its own random factor, so residuals
// within a condition are correlated), the Jacobian interval of the load exponent is far too
// narrow and the leave-one-condition-out jackknife is not; the block bootstrap carries the
// exponents' uncertainty into the reference band, which widens where the reference
// extrapolates.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calibrate/fit.hpp"

using namespace ts::calibrate;
using ts::laws::Family;

namespace {

// 12 conditions q in {230, 300, 370} x s3' in {10, 30} x f in {10, 20}, log law 4 + 2.5 ln N
// at (300 kPa, 10 kPa, 15 Hz), G = (q/300)^1.6 (s3/10)^-0.5 (f/15)^0.4, each condition times
// exp(0.1 z) (10 % condition-to-condition scatter), point noise 0.2 %.
std::vector<Series> scattered(std::uint64_t seed) {
  std::vector<Series> out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  for (double q : {230.0, 300.0, 370.0})
    for (double s3 : {10.0, 30.0})
      for (double f : {10.0, 20.0}) {
        const double G = std::pow(q / 300.0, 1.6) * std::pow(s3 / 10.0, -0.5) * std::pow(f / 15.0, 0.4) * std::exp(0.1 * z(rng));
        Series s;
        s.label = "q=" + std::to_string(q) + " s3=" + std::to_string(s3) + " f=" + std::to_string(f);
        s.deviator_kpa = q;
        s.confining_kpa = s3;
        s.frequency_hz = f;
        const double top = G * (4.0 + 2.5 * std::log(1e5));
        for (int i = 0; i < 30; ++i) {
          const double n = std::pow(1e5, i / 29.0);
          s.n.push_back(n);
          s.y.push_back(G * (4.0 + 2.5 * std::log(n)) + 0.002 * top * z(rng));
        }
        out.push_back(s);
      }
  return out;
}

FitOptions opts() {
  FitOptions o;
  o.family = Family::Log;
  o.ref = {300.0, 10.0, 15.0};
  return o;
}

}  // namespace

TEST_CASE("jackknife intervals cover the load exponent where the Jacobian interval does not", "[calibrate][intervals]") {
  // 20 data sets. A 95 % interval misses 1 in 20: misses ~ Binomial(20, 0.05), P(>= 5) = 1.6 %.
  // The jackknife on 12 conditions with t(11) is close to nominal (measured: see INFO); the
  // Jacobian interval treats 30 points of one condition as 30 independent draws, so it is
  // about sqrt(30) too narrow and misses most of the time (measured: see INFO).
  int miss_jac = 0, miss_jk = 0;
  double ratio = 0.0, se_jk = 0.0, se_jac = 0.0;
  std::vector<double> est;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const std::vector<Series> d = scattered(seed);
    Fit f = fit_law(d, opts());
    jackknife(d, opts(), f);
    REQUIRE(f.jk_std_error.size() == f.theta.size());
    std::size_t jn = 0;
    while (f.names[jn] != "n_load") ++jn;
    const double err = std::fabs(f.exponent[0] - 1.6);
    miss_jac += err > f.t975 * f.std_error[jn];
    miss_jk += err > f.jk_t975 * f.jk_std_error[jn];
    ratio += f.jk_std_error[jn] / f.std_error[jn] / 20.0;
    se_jk += f.jk_std_error[jn] / 20.0;
    se_jac += f.std_error[jn] / 20.0;
    est.push_back(f.exponent[0]);
  }
  // The reference for a standard error: the spread of the estimate over the 20 data sets
  // (its own sd has a relative standard error 1/sqrt(2 x 19) = 16 %).
  double mean = 0.0, sd = 0.0;
  for (double e : est) mean += e / 20.0;
  for (double e : est) sd += (e - mean) * (e - mean) / 19.0;
  sd = std::sqrt(sd);
  INFO("sd of n over the data sets " << sd << ", mean se: jackknife " << se_jk << ", Jacobian " << se_jac);
  // The jackknife is known to err on the large side (Efron & Stein 1981); within 0.6-2.5 x the
  // true spread (three of its standard errors below, a factor the user still reads correctly
  // above), while the Jacobian se is under a third of it.
  CHECK(se_jk > 0.6 * sd);
  CHECK(se_jk < 2.5 * sd);
  CHECK(se_jac < sd / 3.0);
  INFO("misses of 20: Jacobian " << miss_jac << ", jackknife " << miss_jk << "; mean se ratio jackknife/Jacobian " << ratio);
  CHECK(miss_jk <= 4);
  CHECK(miss_jac >= 8);
  CHECK(ratio > 2.0);
}

TEST_CASE("block bootstrap: the band at the reference widens where the reference extrapolates in load", "[calibrate][intervals]") {
  // The same data fitted with the reference at the data's centre (300 kPa) and beyond them
  // (420 kPa, 1.14 x the largest load). Between conditions the load exponent varies (its
  // jackknife se), and the reference curve at 420 kPa is the data's curve times
  // (420/q)^n: its relative spread grows by about se(n) ln(420/300) = se(n) x 0.34. The
  // relative P10-P90 width at N = 1e5 must therefore be larger at 420 kPa.
  const std::vector<Series> d = scattered(5);
  auto width = [&](double q_ref) {
    FitOptions o = opts();
    o.ref.deviator_kpa = q_ref;
    const Fit f = fit_law(d, o);
    const Bands b = bootstrap(d, o, f, 100, 1e5, 0.0);
    REQUIRE(b.by_condition);
    return (b.p90.back() - b.p10.back()) / b.p50.back();
  };
  const double centre = width(300.0), beyond = width(420.0);
  INFO("relative P10-P90 width: " << centre << " at 300 kPa, " << beyond << " at 420 kPa");
  CHECK(beyond > centre * 1.05);
}

TEST_CASE("jackknife: a condition that alone holds a level leaves the interval undefined, said so", "[calibrate][intervals]") {
  // Five conditions, only one at 370 kPa: leaving it out leaves one load level, so n is not
  // identified without it and its jackknife interval cannot be formed.
  std::vector<Series> d = scattered(3);
  std::vector<Series> few;
  for (const Series& s : d)
    if (s.deviator_kpa == 300.0) few.push_back(s);
  few.push_back(d.back());  // the 370 kPa, 30 kPa, 20 Hz condition
  REQUIRE(few.size() == 5);
  Fit f = fit_law(few, opts());
  jackknife(few, opts(), f);
  CHECK_THAT(f.jk_note, Catch::Contains("leaves a fitted factor without its levels"));
  REQUIRE(f.jk_std_error.size() == f.theta.size());
  CHECK(std::isinf(f.jk_std_error[0]));
  // Two conditions: no jackknife at all.
  Fit g = fit_law({few[0], few[4]}, opts());
  jackknife({few[0], few[4]}, opts(), g);
  CHECK(g.jk_std_error.empty());
  CHECK_THAT(g.jk_note, Catch::Contains("fewer than three"));
}
