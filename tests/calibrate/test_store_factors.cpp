// What reaches the runtime: the whole factor model in the calibration row (additive columns,
// runtime/calibration_factors), read back by the runtime's Store::load_calibration and
// evaluated by runtime/laws/factors as the calibrator's own factor; the speed-to-frequency
// mapping; a store killed at random points leaves whole rows only.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/report.hpp"
#include "laws/factors.hpp"
#include "store.hpp"

using namespace ts::calibrate;
using ts::laws::FactorModel;

namespace {

namespace fs = std::filesystem;

// 12 synthetic conditions (q 100-230 kPa, s3' 10-60 kPa, 10 and 20 Hz) from the stress-ratio
// law with M = 30, m = 0.8, j = 0.4 at the reference (230, 30, 15 Hz), written as a
// calibration_data CSV (strain of the 300 mm layer; 0.4 + 0.25 ln N mm at the reference, so the
// largest, at q/s3' = 23, ends near 7 % strain, far from the collapse cut-off).
std::string synthetic_csv(const fs::path& dir) {
  const std::string path = (dir / "sr.csv").string();
  std::ofstream f(path);
  f << "source,confining_kPa,cyclic_deviator_max_kPa,frequency_Hz,vci_pct,quantity,cycles,value_fraction\n" << std::setprecision(10);
  auto h = [](double x) { return x / (1.0 - x); };
  for (double q : {100.0, 150.0, 230.0})
    for (double s3 : {10.0, 60.0})
      for (double fr : {10.0, 20.0}) {
        const double G = std::pow(h(q / s3 / 30.0) / h(230.0 / 30.0 / 30.0), 0.8) * std::pow(fr / 15.0, 0.4);
        for (int i = 0; i < 25; ++i) {
          const double n = std::pow(1e5, i / 24.0);
          f << "syn," << s3 << "," << q << "," << fr << ",,axial_strain," << n << "," << G * (0.4 + 0.25 * std::log(n)) / 300.0 << "\n";
        }
      }
  return path;
}

CampaignOptions options(const std::string& csv, const std::string& factors) {
  CampaignOptions co;
  co.csv_files = {csv};
  co.fit.ref = {230.0, 30.0, 15.0};
  co.law = "log";
  co.factors = factors;
  co.bootstrap = 0;
  co.per_condition = false;
  co.jackknife = false;
  return co;
}

}  // namespace

TEST_CASE("factor model: closed forms and the speed-frequency mapping", "[calibrate][store]") {
  FactorModel p;
  p.n = 1.6;
  p.k = -0.5;
  p.j = 0.4;
  CHECK(p.factor(420e3, 10e3, 15.0) == Approx(1.0));
  CHECK(p.factor(210e3, 40e3, 30.0) == Approx(std::pow(0.5, 1.6) * std::pow(4.0, -0.5) * std::pow(2.0, 0.4)));
  CHECK(p.factor(210e3, std::nan(""), std::nan("")) == Approx(std::pow(0.5, 1.6)));  // unknown: at the reference
  FactorModel s;
  s.kind = FactorModel::Kind::StressRatio;
  s.ref_deviator_pa = 230e3;
  s.ref_confining_pa = 30e3;
  s.m = 0.8;
  s.M = 30.0;
  s.j = 0.4;
  CHECK(s.check().empty());
  const double hr = (23.0 / 3.0 / 30.0) / (1.0 - 23.0 / 3.0 / 30.0);
  CHECK(s.factor(270e3, 10e3, 15.0) == Approx(std::pow(9.0 / hr, 0.8)));  // eta = 27 = 0.9 M: h = 9
  CHECK(std::isinf(s.factor(310e3, 10e3, 15.0)));                       // beyond M
  s.ref_deviator_pa = 420e3;
  s.ref_confining_pa = 10e3;  // eta_ref = 42 > M
  CHECK_THAT(s.check(), Catch::Contains("beyond the failure line"));
  // Sun et al. (2016): 5-60 Hz ~ 40-400 km/h; at 2 m per cycle 110 km/h is 15.3 Hz and 40 and
  // 400 km/h are 5.6 and 56 Hz, within 12 % of the paper's ends.
  CHECK(ts::laws::frequency_from_speed(110.0, 2.0) == Approx(110.0 / 3.6 / 2.0));
  CHECK(ts::laws::frequency_from_speed(40.0, 2.0) == Approx(5.0).epsilon(0.12));
  CHECK(ts::laws::frequency_from_speed(400.0, 2.0) == Approx(60.0).epsilon(0.12));
  CHECK(ts::laws::frequency_from_speed(0.0, 2.0) == 0.0);
}

TEST_CASE("the stored row carries every factor; the runtime reads them and evaluates the calibrator's G", "[calibrate][store]") {
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_store_factors";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string csv = synthetic_csv(dir), rt = (dir / "rt.sqlite").string();
  // An old row first (written without the factor columns): read as power, k = j = 0.
  {
    ts::runtime::Store st(rt);
    st.exec("INSERT INTO calibration(created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
            "VALUES('2026-01-01T00:00:00Z', 'log', 'a=1 b=1', 'a=1 b=1', 'a=1 b=1', 1.6)");
  }
  for (const char* fam : {"power", "stress-ratio"}) {
    INFO(fam);
    const Campaign c = run_campaign(options(csv, fam), nullptr);
    REQUIRE(c.extrapolation.empty());
    const std::int64_t id = store_calibration(c, rt);
    ts::runtime::Store st(rt);
    const ts::runtime::Calibration cal = st.load_calibration(id);
    REQUIRE(cal.has_factors);
    CHECK(ts::laws::kind_name(cal.factors.kind) == std::string(fam));
    CHECK(cal.factors.ref_deviator_pa == 230e3);
    CHECK(cal.factors.ref_confining_pa == 30e3);
    CHECK(cal.factors.ref_frequency_hz == 15.0);
    CHECK(cal.factors.j == c.best().exponent[2]);
    // The runtime's G equals the calibrator's at every condition of the data (round-off of
    // exp/log only: 1e-12).
    for (const Series& s : c.settlement)
      CHECK(cal.factors.factor(1e3 * s.deviator_kpa, 1e3 * s.confining_kpa, s.frequency_hz) ==
            Approx(c.best().factor(s)).epsilon(1e-12));
    if (std::string(fam) == "stress-ratio") {
      CHECK(cal.factors.M == c.best().failure_ratio);
      CHECK(cal.factors.M == Approx(30.0).epsilon(0.02));  // exact data: the truth
    }
  }
  ts::runtime::Store st(rt);
  const ts::runtime::Calibration old = st.load_calibration(1);
  CHECK(!old.has_factors);
  CHECK(old.factors.kind == FactorModel::Kind::Power);
  CHECK(old.factors.n == 1.6);
  CHECK(old.factors.k == 0.0);
  // A row whose factors were tampered with is refused with a clear error.
  st.exec("UPDATE calibration SET factor_family='cubic' WHERE calibration_id=2");
  CHECK_THROWS_WITH(st.load_calibration(2), Catch::Contains("unknown factor_family \"cubic\""));
}

TEST_CASE("a store killed at random points leaves only whole rows (row and factors together)", "[calibrate][store]") {
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_store_kill";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string csv = synthetic_csv(dir), rt = (dir / "rt.sqlite").string();
  const Campaign c = run_campaign(options(csv, "stress-ratio"), nullptr);
  // Time of one store on this machine, so the kills fall across whole stores and inside them.
  const auto t0 = std::chrono::steady_clock::now();
  store_calibration(c, rt);
  const double one_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> when(0.0, 8.0 * one_us + 2000.0);
  std::int64_t rows_before = 1;
  for (int round = 0; round < 8; ++round) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      try {
        for (int i = 0; i < 1000; ++i) store_calibration(c, rt);
      } catch (...) {
        _exit(3);
      }
      _exit(0);
    }
    usleep(static_cast<useconds_t>(when(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ts::runtime::Store st(rt);
    sqlite3_stmt* q = nullptr;
    REQUIRE(sqlite3_prepare_v2(st.handle(), "SELECT COUNT(*), SUM(factor_family IS NULL) FROM calibration", -1, &q, nullptr) == SQLITE_OK);
    REQUIRE(sqlite3_step(q) == SQLITE_ROW);
    const std::int64_t rows = sqlite3_column_int64(q, 0), missing = sqlite3_column_int64(q, 1);
    sqlite3_finalize(q);
    INFO("round " << round << ": rows " << rows);
    CHECK(missing == 0);             // no row without its factors
    CHECK(rows >= rows_before);      // nothing stored was lost
    rows_before = rows;
    const ts::runtime::Calibration cal = st.load_calibration(0);
    CHECK(cal.has_factors);
    CHECK(cal.factors.M == c.best().failure_ratio);
  }
}
