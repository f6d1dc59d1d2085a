// tracksettle-plan's queries on databases built from known state, against closed forms of the
// log law (plan_fixture.hpp): due order and dates, forecasts, what-if ratios, schedules.
#include <catch2/catch.hpp>

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <fstream>
#include <cmath>
#include <random>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "plan_fixture.hpp"
#include "schedule.hpp"
#include "timefmt.hpp"
#include "decode.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

using namespace plan_test;
using ts::planning::iso_utc;

namespace {

ts::plan::Context ctx(const std::string& db) {
  ts::plan::Context c;
  c.db_path = db;
  c.format = ts::planning::Format::Csv;
  c.now_text = "2027-01-01T00:00:00Z";
  return c;
}

std::int64_t at_days(double days) { return kT0 + static_cast<std::int64_t>(days * kDay * 1e6); }

// Rates put the P50 date `days` (+ half a second, so the whole second shown is exact) after kT0.
SegmentSpec due_in(const std::string& id, double days, const std::string& line = "L1") {
  SegmentSpec s;
  s.id = id;
  s.line = line;
  s.s10 = 5;
  s.s50 = 10;
  s.s90 = 11;
  s.rate = rate_for(10, 12, 2, 2, days + 0.5 / kDay);
  return s;
}

void put_bins(const std::string& db, const std::string& seg, std::vector<float> loads, std::vector<std::int64_t> axles) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, "INSERT INTO source_cursor VALUES('src', ?1, 1, 1, ?2, ?3, ?4, -1)", -1, &st, nullptr) == SQLITE_OK);
  sqlite3_bind_text(st, 1, seg.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st, 2, static_cast<int>(loads.size()));
  sqlite3_bind_blob(st, 3, loads.data(), static_cast<int>(4 * loads.size()), SQLITE_TRANSIENT);
  sqlite3_bind_blob(st, 4, axles.data(), static_cast<int>(8 * axles.size()), SQLITE_TRANSIENT);
  REQUIRE(sqlite3_step(st) == SQLITE_DONE);
  sqlite3_finalize(st);
  sqlite3_close(h);
}

}  // namespace

TEST_CASE("due: ranked by P50 date, dates from the closed form, horizon, line and limit filters", "[plan]") {
  const std::string db = fresh_db("ts_plan_due.sqlite", {due_in("A", 30), due_in("B", 10), due_in("C", 100),
                                                          due_in("D", 400), due_in("F", 5, "L2"),
                                                          SegmentSpec{"E", "L1", 0, 0, 8, 12, 0, 0, 0, 0, 1, false}});
  auto c = ctx(db);
  std::ostringstream out;
  ts::plan::run_due(c, {"180d", "", "p50", 0.0}, out);
  const auto rows = csv(out.str());
  REQUIRE(rows.size() == 5);  // header + F, B, A, C (D is 400 d out, E has no traffic)
  CHECK(rows[0][1] == "segment_id");
  const std::vector<std::pair<std::string, double>> want = {{"F", 5}, {"B", 10}, {"A", 30}, {"C", 100}};
  for (std::size_t k = 0; k < want.size(); ++k) {
    const auto& r = rows[k + 1];
    CHECK(r[1] == want[k].first);
    CHECK(r[8] == iso_utc(at_days(want[k].second)));  // date_p50
    // P10 date: the P90 curve (a=3, b=3) from 11 mm to 12 mm at the same rate.
    const double rate = rate_for(10, 12, 2, 2, want[k].second + 0.5 / kDay);
    const double p10_s = (n_of(12, 3, 3) - n_of(11, 3, 3)) / rate;
    CHECK(r[7] == iso_utc(kT0 + static_cast<std::int64_t>(p10_s * 1e6)));
    // P90 date: the P10 curve from 5 mm (e^11 - e^4 cycles); none beyond the runtime's 50 years.
    const double p90_s = (n_of(12, 1, 1) - n_of(5, 1, 1)) / rate;
    CHECK(r[9] == (p90_s > 50 * 365.25 * kDay ? "" : iso_utc(kT0 + static_cast<std::int64_t>(p90_s * 1e6))));
    // days_p50 printed to 10 significant digits: the half second is 5.8e-6 d.
    CHECK(std::stod(r[10]) == Approx(want[k].second + 0.5 / kDay).epsilon(1e-9));
    CHECK(std::stod(r[12]) == Approx(rate * kDay).epsilon(1e-9));  // axles/day, 1 cycle per axle
  }
  SECTION("--line") {
    std::ostringstream o;
    ts::plan::run_due(c, {"180d", "L2", "p50", 0.0}, o);
    const auto r = csv(o.str());
    REQUIRE(r.size() == 2);
    CHECK(r[1][1] == "F");
  }
  SECTION("--limit-mm: the P50 curve to 14 mm takes (e^6 - e^4) / (e^5 - e^4) times as long") {
    std::ostringstream o;
    ts::plan::run_due(c, {"3y", "", "p50", 14.0}, o);
    const auto r = csv(o.str());
    REQUIRE(r.size() == 5);
    const double k = (n_of(14, 2, 2) - n_of(10, 2, 2)) / (n_of(12, 2, 2) - n_of(10, 2, 2));
    CHECK(std::stod(r[1][10]) == Approx((5 + 0.5 / kDay) * k).epsilon(1e-9));
    CHECK(r[1][6] == "14");
  }
  SECTION("--by p10: the earliest date decides") {
    std::ostringstream o;
    ts::plan::run_due(c, {"1d", "", "p10", 0.0}, o);
    const auto r = csv(o.str());
    // p10 time / p50 time = (e^3 - e^(8/3)) / (e^5 - e^4) = 0.0607: F (0.30 d) and B (0.61 d) only.
    REQUIRE(r.size() == 3);
    CHECK(r[1][1] == "F");
    CHECK(r[2][1] == "B");
  }
}

TEST_CASE("segment: forecast by strain hardening, 2 + 2 ln(e^4 + r t) on the P50 curve", "[plan]") {
  const std::string db = fresh_db("ts_plan_segment.sqlite", {due_in("A", 60)});
  auto c = ctx(db);
  std::ostringstream out;
  ts::plan::run_segment(c, "A", out);
  // CSV: the state table, a blank line, maintenance, a blank line, the forecast.
  const std::string text = out.str();
  const auto fc = csv(text.substr(text.rfind("months,")));
  REQUIRE(fc.size() == 5);
  const double r = rate_for(10, 12, 2, 2, 60 + 0.5 / kDay);
  const int months[] = {1, 3, 6, 12};
  for (int k = 0; k < 4; ++k) {
    const double t = months[k] * 365.25 / 12 * kDay;
    CHECK(std::stod(fc[static_cast<std::size_t>(k + 1)][2]) == Approx(1 + std::log(std::exp(4.0) + r * t)).epsilon(1e-9));
    CHECK(std::stod(fc[static_cast<std::size_t>(k + 1)][3]) == Approx(2 + 2 * std::log(std::exp(4.0) + r * t)).epsilon(1e-9));
    CHECK(std::stod(fc[static_cast<std::size_t>(k + 1)][4]) == Approx(3 + 3 * std::log(std::exp(8.0 / 3) + r * t)).epsilon(1e-9));
  }
  CHECK(fc[1][5] == "p90");  // 30.4 d: past the P10 date (3.6 d), before the P50 date (60 d)
  CHECK(fc[2][5] == "p50");  // 91 d
  CHECK_THROWS_AS(ts::plan::run_segment(c, "nope", out), ts::plan::UsageError);
}

TEST_CASE("whatif: traffic factor, loaded axle load and speed from the load exponent", "[plan]") {
  const std::string db = fresh_db("ts_plan_whatif.sqlite", {due_in("A", 30), due_in("B", 60)});
  put_bins(db, "A", {5.0f, 30.0f}, {100, 100});
  auto c = ctx(db);
  auto run = [&](ts::plan::WhatifArgs a) {
    std::ostringstream o;
    ts::plan::run_whatif(c, a, o);
    auto r = csv(o.str());
    std::map<std::string, std::vector<std::string>> by;
    for (std::size_t k = 1; k < r.size(); ++k) by[r[k][0]] = r[k];
    return by;
  };
  SECTION("--traffic-factor 2 halves every remaining time") {
    ts::plan::WhatifArgs a;
    a.traffic_factor = 2.0;
    const auto r = run(a);
    for (const char* s : {"A", "B"}) CHECK(std::stod(r.at(s)[9]) == Approx(0.5).epsilon(1e-9));
  }
  // Time on the P50 curve from 10 to 12 mm at load factor F: (N(12/F) - N(10/F)) / rate.
  auto years = [](double F, double days) {
    const double rate = rate_for(10, 12, 2, 2, days + 0.5 / kDay);
    return (n_of(12 / F, 2, 2) - n_of(10 / F, 2, 2)) / rate / (365.25 * kDay);
  };
  SECTION("--axle-load 32t: the 30 t bin becomes 32 t, the 5 t bin stays (n = 2)") {
    ts::plan::WhatifArgs a;
    a.axle_load = "32t";
    const auto r = run(a);
    const double e = 5.0 / 30.0;
    const double F = (std::pow(32.0 / 30.0, 2) + e * e) / (1 + e * e);
    CHECK(std::stod(r.at("A")[4]) == Approx(F).epsilon(1e-9));
    CHECK(std::stod(r.at("A")[8]) == Approx(years(F, 30)).epsilon(1e-7));
    // B has no counted bins: its stored factor 1 is uniform 30 t traffic, so F = (32/30)^2.
    CHECK(std::stod(r.at("B")[4]) == Approx(std::pow(32.0 / 30.0, 2)).epsilon(1e-9));
    CHECK(std::stod(r.at("B")[8]) == Approx(years(std::pow(32.0 / 30.0, 2), 60)).epsilon(1e-7));
  }
  SECTION("--speed 100 from 80 km/h: Eisenmann's factor 1 + 0.6 (1 + (V - 60)/140), squared") {
    ts::plan::WhatifArgs a;
    a.speed_kmh = 100;
    const auto r = run(a);
    const double k = (1 + 0.6 * (1 + 40.0 / 140)) / (1 + 0.6 * (1 + 20.0 / 140));
    CHECK(std::stod(r.at("A")[4]) == Approx(k * k).epsilon(1e-9));
    CHECK(std::stod(r.at("A")[8]) == Approx(years(k * k, 30)).epsilon(1e-7));
  }
  SECTION("bad values are usage errors") {
    ts::plan::WhatifArgs a;
    a.axle_load = "heavy";
    CHECK_THROWS_AS(run(a), ts::plan::UsageError);
    a.axle_load.clear();
    a.traffic_factor = -1;
    CHECK_THROWS_AS(run(a), ts::plan::UsageError);
  }
}

namespace {

// A segment whose P10 date (P90 curve, a=3 b=3, limit 12) is `deadline_d` days out and whose
// life from a fresh tamping is `life_d` days: rate = e^3 / life, N_now = e^3 - rate deadline.
SegmentSpec keep(const std::string& id, const std::string& line, double from, double deadline_d, double life_d) {
  SegmentSpec s;
  s.id = id;
  s.line = line;
  s.from_m = from;
  s.to_m = from + 200;
  s.rate = std::exp(3.0) / (life_d * kDay);
  const double n_now = std::exp(3.0) - s.rate * deadline_d * kDay;
  s.s90 = n_now >= 1 ? 3 + 3 * std::log(n_now) : 3 * n_now;  // the law's linear start below N = 1
  s.s50 = 0.8 * s.s90;
  s.s10 = 0.6 * s.s90;
  return s;
}

ts::planning::Schedule plan(const std::string& db, int crews, int per_week, double horizon_d, double possession_m = 1000) {
  ts::planning::LineDb d(db);
  ts::planning::Forecaster f(d.calibrations(), {});
  ts::planning::ScheduleOptions o;
  o.crews = crews;
  o.per_week = per_week;
  o.start_utime = kT0;
  o.horizon_s = horizon_d * kDay;
  o.possession_m = possession_m;
  static std::vector<ts::planning::PlanSegment> segs;
  segs = d.segments({});
  return ts::planning::plan_tamping(segs, f, o);
}

}  // namespace

TEST_CASE("schedule: as late as feasible, earliest due first, what cannot be kept", "[plan]") {
  // Three lines (no neighbours), deadlines 2, 9 and 10 days, one possession a week: weeks 0 and 1
  // are the only slots before day 10, so one of the three cannot be kept.
  const std::string db = fresh_db("ts_plan_sched.sqlite", {keep("a", "L1", 0, 2, 100), keep("b", "L2", 0, 9, 100),
                                                            keep("c", "L3", 0, 10, 100)});
  const auto p = plan(db, 1, 1, 21);
  REQUIRE(p.visits.size() == 3);
  CHECK(p.visits[0].week == 0);
  CHECK(p.visits[1].week == 1);
  CHECK(p.visits[2].week == 2);
  CHECK(p.visits[0].kept);
  CHECK(p.visits[1].kept);
  CHECK_FALSE(p.visits[2].kept);
  REQUIRE(p.missed.size() == 1);
  CHECK(p.missed[0].visit_utime == at_days(14));
  // The settlement at a visit: the P90 curve at the visit time, 3 + 3 ln(N_now + rate t).
  const SegmentSpec a = keep("a", "L1", 0, 2, 100);
  CHECK(p.visits[0].settlement_mm[2] == Approx(a.s90).epsilon(1e-12));
  const SegmentSpec c = keep("c", "L3", 0, 10, 100);
  CHECK(p.visits[2].settlement_mm[2] ==
        Approx(3 + 3 * std::log(std::exp((c.s90 - 3) / 3) + c.rate * 14 * kDay)).epsilon(1e-9));
  CHECK(p.visits[2].settlement_mm[2] > 12.0);
  // Three crews: week 0 needs only the 2-day one; the other two wait for week 1 (latest).
  const auto q = plan(db, 3, 1, 21);
  REQUIRE(q.visits.size() == 3);
  CHECK(q.visits[0].week == 0);
  CHECK(q.visits[1].week == 1);
  CHECK(q.visits[2].week == 1);
  CHECK(q.missed.empty());
}

TEST_CASE("schedule: a neighbour joins the possession only when that saves a visit", "[plan]") {
  SECTION("life 100 d > 70 d horizon: tamping B (due day 30) with A saves B's own visit") {
    const std::string db = fresh_db("ts_plan_group.sqlite", {keep("A", "L1", 0, 2, 100), keep("B", "L1", 200, 30, 100),
                                                              keep("C", "L1", 400, 300, 1000), keep("D", "L2", 200, 31, 100)});
    const auto p = plan(db, 1, 1, 70);
    REQUIRE(p.visits.size() == 3);  // A+B in week 0, D (other line) alone in week 4
    CHECK(p.visits[0].possession == p.visits[1].possession);
    CHECK(p.visits[1].grouped);
    CHECK(p.visits[2].week == 4);
    CHECK(p.possessions == 2);
    CHECK(p.missed.empty());
  }
  SECTION("life 20 d, due day 20: floor(70/20) = 1 + floor(50/20) visits, so B keeps its own dates") {
    const std::string db = fresh_db("ts_plan_group2.sqlite", {keep("A", "L1", 0, 2, 100), keep("B", "L1", 200, 20, 20)});
    const auto p = plan(db, 1, 1, 70);
    std::vector<int> b_weeks;
    for (const auto& v : p.visits) {
      if (v.segment == 1) b_weeks.push_back(v.week);
    }
    // Day 20 -> week 2 (day 14); then 14 + 20 = 34 -> week 4, 48 -> week 6, 62 -> week 8, 76 > 70.
    CHECK(b_weeks == std::vector<int>{2, 4, 6, 8});
    CHECK(p.possessions == 5);
    CHECK(p.missed.empty());
  }
  SECTION("a possession is at most possession_m long") {
    const std::string db = fresh_db("ts_plan_group3.sqlite", {keep("A", "L1", 0, 2, 100), keep("B", "L1", 200, 30, 100)});
    const auto p = plan(db, 1, 1, 70, 300);
    REQUIRE(p.visits.size() == 2);
    CHECK(p.visits[0].possession != p.visits[1].possession);
  }
}

TEST_CASE("schedule: random lines against a reference (unit jobs, weekly capacity)", "[plan]") {
  // Reference for one deadline per segment (lives beyond the horizon) and no grouping: the least
  // number of deadlines that cannot be kept with C a week is what the greedy drop gives, in
  // deadline order (Moore-Hodgson with unit jobs: any job can be the one dropped).
  std::mt19937 rng(14);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 5 + static_cast<int>(rng() % 30), crews = 1 + static_cast<int>(rng() % 2),
              per_week = 1 + static_cast<int>(rng() % 2);
    const int C = crews * per_week;
    std::vector<SegmentSpec> segs;
    std::vector<double> deadlines;
    std::uniform_real_distribution<double> u(0.5, 60.0);
    for (int k = 0; k < n; ++k) {
      const double d = u(rng);
      deadlines.push_back(d);
      segs.push_back(keep("s" + std::to_string(k), "L" + std::to_string(k % 3), 200.0 * k, d, 1000));
    }
    const std::string db = fresh_db("ts_plan_random.sqlite", segs);
    const double horizon = 70;
    const auto p = plan(db, crews, per_week, horizon, 100);  // 100 m < a segment: no grouping
    std::sort(deadlines.begin(), deadlines.end());
    int count = 0, late = 0;
    for (double d : deadlines) {
      ++count;
      if (count > C * (static_cast<int>(d / 7) + 1)) {
        --count;
        ++late;
      }
    }
    INFO("trial " << trial << " n " << n << " C " << C);
    CHECK(static_cast<int>(p.missed.size()) == late);
    // Capacity per week and crew, every segment visited once, kept = visited by its deadline.
    std::map<std::pair<int, int>, int> per_crew;
    std::set<std::size_t> seen;
    for (const auto& v : p.visits) {
      per_crew[{v.week, v.crew}]++;
      CHECK(seen.insert(v.segment).second);
      CHECK(v.kept == (v.utime <= v.deadline_utime));
      if (v.kept) CHECK(v.settlement_mm[2] <= 12.0 + 1e-9);
    }
    for (const auto& [k, m] : per_crew) CHECK(m <= per_week);
    // Every deadline lies inside the 70-day horizon: each segment is visited or reported unvisited.
    int unvisited = 0;
    for (const auto& m : p.missed) unvisited += m.visit_utime < 0;
    CHECK(static_cast<int>(seen.size()) + unvisited == n);
  }
}

TEST_CASE("a query answers while a writer holds a write transaction (WAL reader)", "[plan]") {
  const std::string db = fresh_db("ts_plan_wal.sqlite", {due_in("A", 30), due_in("B", 10)});
  sqlite3* w = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &w) == SQLITE_OK);
  REQUIRE(sqlite3_exec(w, "BEGIN IMMEDIATE; UPDATE segment_state SET settlement_mm = 11.5 WHERE segment_id = 'A'",
                       nullptr, nullptr, nullptr) == SQLITE_OK);
  // The reader sees the last committed state at once (no busy wait), and the writer then commits.
  auto c = ctx(db);
  std::ostringstream out;
  ts::plan::run_due(c, {"180d", "", "p50", 0.0}, out);
  const auto rows = csv(out.str());
  REQUIRE(rows.size() == 3);
  CHECK(rows[2][1] == "A");
  CHECK(rows[2][5] == "10");  // settlement_mm as committed, not the open transaction's 11.5
  CHECK(sqlite3_exec(w, "COMMIT", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(w);
  std::ostringstream again;
  auto c2 = ctx(db);
  ts::plan::run_due(c2, {"180d", "", "p50", 0.0}, again);
  // A now: (e^5 - e^4.75) / (e^5 - e^4) x 30 d = 10.5 d, after B's 10 d.
  const auto after = csv(again.str());
  REQUIRE(after.size() == 3);
  CHECK(after[2][1] == "A");
  CHECK(after[2][5] == "11.5");
}

TEST_CASE("missing, foreign and corrupt databases are usage errors naming --db", "[plan]") {
  const auto dir = std::filesystem::temp_directory_path();
  auto expect = [](const std::string& path, const std::string& what) {
    auto c = ctx(path);
    std::ostringstream out;
    try {
      ts::plan::run_due(c, {"180d", "", "p50", 0.0}, out);
      FAIL("no error for " << path);
    } catch (const ts::plan::UsageError& e) {
      const std::string m = e.what();
      CHECK(m.rfind("--db: ", 0) == 0);
      CHECK(m.find(what) != std::string::npos);
    }
  };
  expect((dir / "ts_plan_missing.sqlite").string(), "no such database file");
  CHECK_FALSE(std::filesystem::exists(dir / "ts_plan_missing.sqlite"));  // read-only: never created
  const std::string foreign = (dir / "ts_plan_foreign.sqlite").string();
  std::filesystem::remove(foreign);
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(foreign.c_str(), &h) == SQLITE_OK);
  REQUIRE(sqlite3_exec(h, "CREATE TABLE t(x); INSERT INTO t VALUES(1)", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(h);
  expect(foreign, "not a tracksettle runtime database");
  const std::string text = (dir / "ts_plan_text.sqlite").string();
  { std::ofstream(text) << "segment_id,limit_mm\nA,12\n"; }
  expect(text, "not a tracksettle runtime database");
  // A runtime database whose calibration text is broken: named, with the calibration.
  const std::string bad = fresh_db("ts_plan_badcal.sqlite", {due_in("A", 30)});
  REQUIRE(sqlite3_open(bad.c_str(), &h) == SQLITE_OK);
  REQUIRE(sqlite3_exec(h, "UPDATE calibration SET params_p50 = 'a=x'", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(h);
  expect(bad, "calibration 1");
}

TEST_CASE("reads during random commits see one committed state each (snapshot per query)", "[plan]") {
  // A writer commits transactions that set every segment's settlement and its cursor's counts to
  // the transaction's number i, at random moments; each reader (one LineDb, as one command) must
  // see a single i across all segments and cursors, never a mix, and never go backwards.
  std::vector<SegmentSpec> specs;
  for (int k = 0; k < 40; ++k) specs.push_back(due_in("s" + std::to_string(k), 30 + k));
  const std::string db = fresh_db("ts_plan_snapshot.sqlite", specs);
  for (const auto& s : specs) put_bins(db, s.id, {30.0f}, {0});
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE segment_state SET settlement_mm = 0", nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(h);
  }
  std::atomic<bool> done{false};
  std::thread writer([&] {
    sqlite3* w = nullptr;
    sqlite3_open(db.c_str(), &w);
    sqlite3_busy_timeout(w, 5000);
    std::mt19937 rng(7);
    for (int i = 1; i <= 150; ++i) {
      const std::string v = std::to_string(i);
      sqlite3_exec(w, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
      sqlite3_exec(w, ("UPDATE segment_state SET settlement_mm = " + v).c_str(), nullptr, nullptr, nullptr);
      std::this_thread::sleep_for(std::chrono::microseconds(rng() % 2000));  // readers run mid-transaction
      std::vector<std::int64_t> axles = {i};
      sqlite3_stmt* st = nullptr;
      sqlite3_prepare_v2(w, "UPDATE source_cursor SET axles = ?1", -1, &st, nullptr);
      sqlite3_bind_blob(st, 1, axles.data(), 8, SQLITE_TRANSIENT);
      sqlite3_step(st);
      sqlite3_finalize(st);
      sqlite3_exec(w, "COMMIT", nullptr, nullptr, nullptr);
      std::this_thread::sleep_for(std::chrono::microseconds(rng() % 1000));
    }
    sqlite3_close(w);
    done = true;
  });
  double last = 0.0;
  int reads = 0, torn = 0, backwards = 0;
  while (!done) {
    ts::planning::LineDb d(db);
    const auto segs = d.segments({});
    const double v = segs.front().settlement_mm[1];
    for (const auto& s : segs) {
      torn += s.settlement_mm[1] != v;
      torn += s.bins.size() != 1 || static_cast<double>(s.bins[0].axles) != v;
    }
    backwards += v < last;
    last = v;
    ++reads;
  }
  writer.join();
  INFO(reads << " reads");
  CHECK(reads > 10);
  CHECK(torn == 0);
  CHECK(backwards == 0);
}

TEST_CASE("measured settlement: the segment shows its points beside the forecast, dates use the posterior, due order",
          "[plan][measurement]") {
  const std::string db = fresh_db("ts_plan_measured.sqlite", {due_in("A", 30), due_in("B", 60), due_in("C", 90)});
  // The runtime assimilates a measurement of C at its state's time: 11.5 mm +- 0.2 mm where the
  // calibration's P50 is 10 mm.
  ts::runtime::Prediction daemon;
  {
    ts::runtime::Store st(db);
    ts::runtime::Engine e(st.load_calibration(0), ts::runtime::Settings{});
    st.load(e);
    tracksettle::settlement_measurement_t m;
    m.utime = kT0;
    m.segment_id = "C";
    m.settlement_mm = 11.5;
    m.sigma_mm = 0.2;
    m.source_id = "car-7";
    m.kind = "levelling";
    std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(buf.data(), 0, static_cast<int>(buf.size()));
    ts::runtime::Measurement d;
    REQUIRE(ts::runtime::decode_measurement(buf.data(), buf.size(), d));
    REQUIRE(e.measure(d, 0.0) == ts::runtime::Outcome::Applied);
    st.commit(e);
    daemon = e.predict(*e.find_segment("C"), 0.0);
  }
  auto c = ctx(db);
  std::ostringstream out;
  ts::plan::run_due(c, {"180d", "", "p50", 0.0}, out);
  const auto rows = csv(out.str());
  REQUIRE(rows.size() == 4);
  // Measured 15 % above its forecast, C (90 days by the calibration) is now due first, on the
  // date the daemon publishes, with the posterior's P50 settlement.
  CHECK(rows[1][1] == "C");
  CHECK(rows[1][8] == iso_utc(daemon.limit_p50_utime));
  CHECK(std::stod(rows[1][5]) == Approx(daemon.settlement_mm).epsilon(1e-9));
  CHECK(daemon.settlement_mm > 11.0);
  CHECK(rows[2][1] == "A");
  CHECK(rows[3][1] == "B");
  std::ostringstream seg;
  ts::plan::run_segment(c, "C", seg);
  const std::string text = seg.str();
  const auto measured = csv(text.substr(text.find("utc,kind,source_id")));
  REQUIRE(measured.size() == 2);
  CHECK(measured[1][0] == iso_utc(kT0));
  CHECK(measured[1][1] == "levelling");
  CHECK(measured[1][2] == "car-7");
  CHECK(std::stod(measured[1][3]) == 11.5);
  CHECK(std::stod(measured[1][4]) == 0.2);
  CHECK(std::stod(measured[1][5]) == Approx(10.0).epsilon(1e-12));  // the calibration's P50 then
  CHECK(std::stod(measured[1][6]) == Approx(daemon.settlement_mm).epsilon(1e-9));  // theta_p50 x 10 mm
  // The forecast goes on from the posterior: P50 settlement a month on on the scaled P50 curve.
  const auto fc = csv(text.substr(text.rfind("months,")));
  CHECK(std::stod(fc[1][3]) > daemon.settlement_mm);
}

TEST_CASE("a schema-3 database (before measured settlement) reads as never measured", "[plan][measurement]") {
  const std::string db = (std::filesystem::temp_directory_path() / "ts_plan_v3.sqlite").string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(db + ext);
  std::filesystem::copy_file(std::string(TRACKSETTLE_SOURCE_DIR) + "/tests/runtime/data/v3_main.sqlite", db);
  ts::planning::LineDb d(db);  // read-only: no migration
  const auto segs = d.segments({});
  REQUIRE(segs.size() == 3);
  for (const auto& s : segs) {
    CHECK_FALSE(s.posterior.measured());
    CHECK(s.settlement_mm == s.state_mm);  // the calibration's bands, as stored
  }
  CHECK(segs[0].axles_total == 40);
  CHECK(d.measurements("").empty());
}
