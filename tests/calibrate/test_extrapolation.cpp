// Extrapolation (offline/calibrate/hull): the data's ranges and load hull against a reference
// model (barycentric coordinates of a triangle), degenerate hulls, and the store refusing a
// reference outside the data unless --allow-extrapolation, which is then recorded.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/hull.hpp"
#include "calibrate/report.hpp"
#include "store.hpp"

using namespace ts::calibrate;

namespace {

Series cond(double s3, double q, double f) {
  Series s;
  s.label = "c";
  s.confining_kpa = s3;
  s.deviator_kpa = q;
  s.frequency_hz = f;
  return s;
}

// The Sun et al. (2016) design: (s3', q) = (10, 230), (30, 230), (60, 230), (60, 370) kPa.
std::vector<Series> sun_design() {
  return {cond(10, 230, 5), cond(30, 230, 10), cond(60, 230, 30), cond(60, 370, 20), cond(60, 370, 5)};
}

const std::string kSun = std::string(TRACKSETTLE_SOURCE_DIR) + "/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv";

}  // namespace

TEST_CASE("data hull: ranges and the (ln s3', ln q) hull of the design", "[calibrate][hull]") {
  const DataHull h = data_hull(sun_design());
  CHECK(h.deviator_kpa.lo == 230.0);
  CHECK(h.deviator_kpa.hi == 370.0);
  CHECK(h.stress_ratio.lo == Approx(230.0 / 60.0));
  CHECK(h.stress_ratio.hi == Approx(23.0));
  CHECK(h.frequency_hz.hi == 30.0);
  REQUIRE(h.load.size() == 3);  // (30, 230) lies on the edge q = 230 and is no corner
  CHECK(h.outside(230, 30, 15).empty());
  CHECK(h.outside(300, 60, 10).empty());  // on the edge s3' = 60 kPa
  // The case: q_ref = 420 kPa at 10 kPa (q/s3' = 42) lies outside q and q/s3'.
  const auto why = h.outside(420, 10, 15);
  REQUIRE(why.size() == 3);
  CHECK_THAT(why[0], Catch::Contains("230-370 kPa"));
  CHECK_THAT(why[1], Catch::Contains("3.833-23"));
  CHECK_THAT(why[2], Catch::Contains("load hull"));
  // Inside every box (q, s3', q/s3' = 10.7, f) but outside the hull: the corner (10 kPa,
  // 370 kPa) was never tested. The hull's upper edge from (10, 230) to (60, 370) passes
  // ln q = ln 230 + ln 3 / ln 6 x ln(370/230) at s3' = 30 kPa, q = 307.9 kPa.
  CHECK(h.outside(300, 30, 15).empty());
  const auto corner = h.outside(320, 30, 15);
  REQUIRE(corner.size() == 1);
  CHECK_THAT(corner[0], Catch::Contains("load hull"));
  CHECK_THAT(h.outside(230, 30, 40)[0], Catch::Contains("f = 40 Hz is outside the data's 5-30 Hz"));
}

TEST_CASE("data hull: random points against barycentric coordinates of the triangle", "[calibrate][hull]") {
  // Reference model: a point lies in the triangle (A, B, C) iff its barycentric coordinates are
  // all >= 0. The points are drawn in the box around it, in log coordinates like the hull.
  const DataHull h = data_hull(sun_design());
  const double ax = std::log(10.0), ay = std::log(230.0), bx = std::log(60.0), by = std::log(230.0), cx = std::log(60.0),
               cy = std::log(370.0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(std::log(8.0), std::log(70.0)), uy(std::log(200.0), std::log(400.0));
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    const double x = ux(rng), y = uy(rng);
    const double det = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy);
    const double l1 = ((by - cy) * (x - cx) + (cx - bx) * (y - cy)) / det;
    const double l2 = ((cy - ay) * (x - cx) + (ax - cx) * (y - cy)) / det;
    const bool want = l1 >= 0.0 && l2 >= 0.0 && 1.0 - l1 - l2 >= 0.0;
    bool in_hull = true;
    for (const std::string& w : h.outside(std::exp(y), std::exp(x), 10.0))
      if (w.find("load hull") != std::string::npos) in_hull = false;
    INFO("s3' " << std::exp(x) << " q " << std::exp(y));
    CHECK(in_hull == want);
    inside += want;
  }
  CHECK(inside > 100);  // the draw exercises both answers
}

TEST_CASE("data hull: one level of a variable is a point, two conditions a segment", "[calibrate][hull]") {
  const DataHull one = data_hull({cond(10, 230, 15)});
  CHECK(one.outside(230, 10, 15).empty());
  CHECK_THAT(one.outside(230, 10, 20)[0], Catch::Contains("15 Hz (one level)"));
  CHECK(!one.outside(231, 10, 15).empty());
  const DataHull seg = data_hull({cond(10, 300, 15), cond(10, 420, 15)});  // the results-database test's runs
  CHECK(seg.outside(420, 10, 15).empty());
  CHECK(seg.outside(350, 10, 15).empty());
  CHECK(!seg.outside(350, 12, 15).empty());
}

TEST_CASE("store refuses a reference outside the data, naming their range; --allow-extrapolation stores and records it",
          "[calibrate][hull]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ts_calibrate_extrapolation";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string rt = (dir / "runtime.sqlite").string();
  CampaignOptions co;
  co.csv_files = {kSun};
  co.bootstrap = 0;
  co.per_condition = false;
  co.jackknife = false;
  co.factors = "power";
  Campaign c = run_campaign(co, nullptr);  // default reference 420 kPa, 10 kPa, 15 Hz
  REQUIRE(!c.extrapolation.empty());
  CHECK_THROWS_WITH(store_calibration(c, rt), Catch::Contains("230-370 kPa") && Catch::Contains("3.833-23") &&
                                                   Catch::Contains("--allow-extrapolation"));
  CHECK(!fs::exists(rt));  // refused before the database is opened
  CHECK_THAT(record_json(c), Catch::Contains("\"reference_inside_data\": false"));
  c.options.allow_extrapolation = true;
  const std::int64_t id = store_calibration(c, rt);
  ts::runtime::Store store(rt);
  CHECK(store.load_calibration(0).id == id);
  CHECK_THAT(record_json(c), Catch::Contains("\"stored_despite_extrapolation\": true"));
  // A reference inside the data (a tested corner) stores without the flag.
  co.fit.ref = {230.0, 10.0, 15.0};
  const Campaign inside = run_campaign(co, nullptr);
  CHECK(inside.extrapolation.empty());
  CHECK(store_calibration(inside, rt) == id + 1);
}
