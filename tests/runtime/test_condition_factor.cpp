// The calibration's whole factor model in the engine: the train speed a count carries sets the
// loading frequency f = v / cycle_length_m, and a calibration with a frequency exponent j scales
// settlement by (f / f_ref)^j (laws/factors.hpp; Sun, Indraratna & Nimbalkar 2016). Settlement
// after n cycles from zero at factor G is G s(n) (strain hardening from S = 0), so two segments
// fed the same axles at two speeds settle in the ratio of their factors, exactly.
#include <catch2/catch.hpp>

#include <cmath>

#include "fixtures.hpp"

using namespace ts::runtime;
using namespace ts::runtime::test;

namespace {

Engine factor_engine(ts::laws::FactorModel f) {
  Calibration c = log_calibration(1.0);
  c.factors = f;
  c.has_factors = true;
  Engine e(c, Settings{});
  Segment s;
  s.warning_mm = 20.0;
  s.limit_mm = 30.0;
  for (const char* id : {"seg-0", "seg-1"}) {
    s.id = id;
    e.add_segment(s);
  }
  return e;
}

double settle(Engine& e, const char* seg, float speed_kmh, float axle_t) {
  auto m = message(seg, 1, {100}, 1, {axle_t});
  m.speed_kmh = speed_kmh;
  REQUIRE(feed(e, m) == Outcome::Applied);
  return e.find_segment(seg)->settlement_mm[1];
}

}  // namespace

TEST_CASE("train speed reaches the settlement through the calibration's frequency factor", "[runtime][factors]") {
  ts::laws::FactorModel f;
  f.kind = ts::laws::FactorModel::Kind::Power;
  f.ref_deviator_pa = 420e3;  // 30 t = 420 kPa (the engine's default mapping)
  f.ref_frequency_hz = 15.0;
  f.n = 1.0;
  f.j = 0.5;
  Engine e = factor_engine(f);
  // 108 km/h = 30 m/s over 2 m per cycle: 15 Hz, the reference (G = 1); 54 km/h: 7.5 Hz.
  const double at_ref = settle(e, "seg-0", 108.0f, 30.0f);
  const double slower = settle(e, "seg-1", 54.0f, 30.0f);
  REQUIRE(at_ref > 0.0);
  CHECK(slower / at_ref == Approx(std::sqrt(0.5)).epsilon(1e-12));
  // Speed 0 (unknown) is the reference frequency.
  Engine e2 = factor_engine(f);
  CHECK(settle(e2, "seg-0", 0.0f, 30.0f) == Approx(at_ref).epsilon(1e-12));
  // A row without the factor model keeps (q/q_ref)^n and ignores the speed.
  Engine plain = make_engine(1.0);
  CHECK(settle(plain, "seg-0", 54.0f, 30.0f) == Approx(at_ref).epsilon(1e-12));
}

TEST_CASE("beyond a stress-ratio law's failure line the factor is capped, not infinite", "[runtime][factors]") {
  // eta = q / s3_ref = 420 kPa / 10 kPa = 42 at the reference; M = 50 puts 36 t axles
  // (q = 504 kPa, eta = 50.4) past the failure line: G = infinity, capped at kMaxConditionFactor.
  ts::laws::FactorModel f;
  f.kind = ts::laws::FactorModel::Kind::StressRatio;
  f.ref_deviator_pa = 420e3;
  f.ref_confining_pa = 10e3;
  f.ref_frequency_hz = 15.0;
  f.m = 0.8;
  f.M = 50.0;
  REQUIRE(f.check().empty());
  Engine e = factor_engine(f);
  const double at_ref = settle(e, "seg-0", 0.0f, 30.0f);
  const double beyond = settle(e, "seg-1", 0.0f, 36.0f);
  CHECK(std::isfinite(beyond));
  CHECK(beyond / at_ref == Approx(kMaxConditionFactor).epsilon(1e-9));
}
