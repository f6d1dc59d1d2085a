// One test per defect reported in issues 18 and 12 (section 0): each sequence as the
// independent publisher sent it, failing on the runtime before its fix.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "fixtures.hpp"

using namespace ts::runtime;
using namespace ts::runtime::test;

namespace {
constexpr std::int64_t kHourUs = 3600000000LL;
constexpr std::int64_t kT0 = 1767225600000000LL;  // message(...) stamps seq k at kT0 + k hours
}  // namespace

TEST_CASE("defect: a duplicated tamping does not erase the traffic after the real one", "[runtime][defects]") {
  Engine e = make_engine();
  REQUIRE(feed(e, message("seg-0", 1, {0, 100, 0})) == Outcome::Applied);
  e.maintenance("seg-0", "tamping", kT0 + kHourUs, 0.0);  // at the last count's time
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == 0.0);
  // +50 axles over the next 2.5 h.
  for (int k = 2; k <= 4; ++k) REQUIRE(feed(e, message("seg-0", k, {0, 100 + 50 * (k - 1) / 3, 0})) == Outcome::Applied);
  const Segment before = *e.find_segment("seg-0");
  REQUIRE(before.settlement_mm[1] > 0.0);
  e.maintenance("seg-0", "tamping", kT0 + kHourUs, 0.0);  // the identical datagram again
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == before.settlement_mm[1]);
  // An older tamping (before the last applied count) must not erase later traffic either.
  e.maintenance("seg-0", "tamping", kT0 + 2 * kHourUs, 0.0);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == before.settlement_mm[1]);
}

TEST_CASE("defect: a maintenance event with utime -1 changes nothing, and every outcome is counted", "[runtime][defects]") {
  Engine e = make_engine();
  REQUIRE(feed(e, message("seg-0", 1, {0, 100, 0})) == Outcome::Applied);
  const double s = e.find_segment("seg-0")->settlement_mm[1];
  const Counters c0 = e.counters();
  e.maintenance("seg-0", "tamping", -1, 0.0);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == s);
  CHECK(e.counters().received == c0.received + 1);
  CHECK(e.counters().malformed == c0.malformed + 1);
  // A valid one is counted as applied.
  e.maintenance("seg-0", "tamping", kT0 + kHourUs, 0.0);
  CHECK(e.counters().received == c0.received + 2);
  CHECK(e.counters().applied == c0.applied + 1);
}

TEST_CASE("defect: staleness is restored after a restart", "[runtime][defects][store]") {
  const std::string db = fresh_db("ts_defect_stale.sqlite", 2);
  const double t_heard = 1.7e9;  // wall clock, Unix seconds
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    REQUIRE(feed_at(e, message("seg-0", 1, {0, 10, 0}), t_heard) == Outcome::Applied);
    st.commit(e);
  }
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  const Segment& s = *e.find_segment("seg-0");
  // stale_after_s = 600: heard 601 s ago is stale, 599 s ago is not; a segment never heard is not.
  CHECK(static_cast<int>(e.predict(s, t_heard + 601.0).status) == 3);
  CHECK(static_cast<int>(e.predict(s, t_heard + 599.0).status) == 0);
  CHECK(static_cast<int>(e.predict(*e.find_segment("seg-1"), t_heard + 601.0).status) == 0);
  CHECK(e.stale_sources(t_heard + 601.0) == 1);
}

TEST_CASE("defect: stale_sources counts sources, not (source, segment) pairs", "[runtime][defects]") {
  Engine e = make_engine();
  Segment extra;
  extra.id = "seg-2";
  e.add_segment(extra);
  // Two sources, each counting all three segments; then both fall silent.
  for (const char* src : {"src-a", "src-b"}) {
    for (const char* seg : {"seg-0", "seg-1", "seg-2"}) {
      auto m = message(seg, 1, {1, 0, 0});
      m.source_id = src;
      REQUIRE(feed_at(e, m, 100.0) == Outcome::Applied);
    }
  }
  CHECK(e.stale_sources(100.0 + 601.0) == 2);
  auto m = message("seg-0", 2, {2, 0, 0});
  REQUIRE(feed_at(e, m, 650.0) == Outcome::Applied);  // src-a heard again on one segment
  CHECK(e.stale_sources(100.0 + 601.0) == 1);
}

TEST_CASE("defect: status at exactly warning_mm and limit_mm", "[runtime][defects]") {
  // README: 1 at or over warning_mm, 2 at or over limit_mm (both inclusive).
  Engine e = make_engine();
  Segment& s = *e.find_segment("seg-0");
  s.settlement_mm = {20.0, 20.0, 20.0};
  CHECK(static_cast<int>(e.predict(s, 0.0).status) == 1);
  s.settlement_mm[1] = std::nextafter(20.0, 0.0);
  CHECK(static_cast<int>(e.predict(s, 0.0).status) == 0);
  s.settlement_mm[1] = 30.0;
  CHECK(static_cast<int>(e.predict(s, 0.0).status) == 2);
  s.settlement_mm[1] = std::nextafter(30.0, 0.0);
  CHECK(static_cast<int>(e.predict(s, 0.0).status) == 1);
}

TEST_CASE("defect: the newest message time survives a restart", "[runtime][defects][store]") {
  const std::string db = fresh_db("ts_defect_newest.sqlite", 2);
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    REQUIRE(feed(e, message("seg-0", 114, {0, 10, 0})) == Outcome::Applied);  // T0 + 114 h
    st.commit(e);
  }
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    // The sequence: another source at T0 + 6 h, then T0 + 115 h (1 h past the stored newest).
    auto early = message("seg-1", 6, {0, 1, 0});
    early.source_id = "src-b";
    CHECK(feed(e, early) == Outcome::Applied);
    CHECK(feed(e, message("seg-0", 115, {0, 11, 0})) == Outcome::Applied);
  }
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  // The first count after a restart, 10 days past the stored newest, is rejected as absurd.
  auto far = message("seg-1", 114 + 240, {0, 99, 0});
  far.source_id = "src-c";
  CHECK(feed(e, far) == Outcome::Rejected);
  CHECK(e.find_segment("seg-1")->axles_total == 0);
}

TEST_CASE("defect: bins whose sum passes int64 are rejected, not wrapped", "[runtime][defects]") {
  Engine e = make_engine();
  const std::int64_t big = std::int64_t{1} << 62;
  CHECK(feed(e, message("seg-0", 1, {big, big, 0})) == Outcome::Rejected);
  CHECK(e.find_segment("seg-0")->axles_total == 0);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == 0.0);
  // Each bin alone far above max_axles_per_message, differences that wrap: rejected too.
  REQUIRE(feed(e, message("seg-0", 2, {5, 0, 0})) == Outcome::Applied);
  CHECK(feed(e, message("seg-0", 3, {INT64_MAX, INT64_MAX, INT64_MAX})) == Outcome::Rejected);
  CHECK(e.find_segment("seg-0")->axles_total == 5);
}

TEST_CASE("defect: a crafted (source, segment) pair cannot add axles to another segment", "[runtime][defects]") {
  Engine e = make_engine();
  // Ids with control characters are malformed...
  auto a = message("seg-0", 1, {0, 10, 0});
  a.source_id = "a\nb";
  CHECK(feed(e, a) == Outcome::Malformed);
  // ...so the pair ("a", "b\nseg-0"), which joined with '\n' gives the same key as ("a\nb", "seg-0"),
  // names an unregistered segment and adds nothing anywhere.
  auto b = message("b\nseg-0", 2, {0, 1000, 0});
  b.source_id = "a";
  CHECK(feed(e, b) != Outcome::Applied);
  CHECK(e.find_segment("seg-0")->axles_total == 0);
  auto del = message("seg-0", 1, {0, 10, 0});
  del.source_id = std::string("src") + '\x7f';
  CHECK(feed(e, del) == Outcome::Malformed);
}

TEST_CASE("defect: a segment that falls silent is published as stale, and again when heard", "[runtime][defects]") {
  Engine e = make_engine();
  auto published = [&] {  // what the daemon's publisher does with changed()
    std::vector<std::string> ids;
    for (const std::uint32_t i : e.changed()) {
      ids.push_back(e.segments()[i].id);
      e.segments()[i].publish = false;
    }
    e.changed().clear();
    return ids;
  };
  REQUIRE(feed_at(e, message("seg-0", 1, {0, 10, 0}), 100.0) == Outcome::Applied);
  CHECK(published() == std::vector<std::string>{"seg-0"});
  CHECK(e.update_stale(100.0 + 600.0) == 0);  // stale only past stale_after_s (600 s)
  CHECK(published().empty());
  CHECK(e.update_stale(100.0 + 600.5) == 1);
  CHECK(published() == std::vector<std::string>{"seg-0"});  // seg-1 was never heard: not stale
  CHECK(e.predict(*e.find_segment("seg-0"), 100.0 + 600.5).status == Status::Stale);
  CHECK(e.update_stale(100.0 + 900.0) == 1);
  CHECK(published().empty());  // published once, when it changed
  REQUIRE(feed_at(e, message("seg-0", 2, {0, 11, 0}), 1000.0) == Outcome::Applied);
  CHECK(published() == std::vector<std::string>{"seg-0"});
  CHECK(e.predict(*e.find_segment("seg-0"), 1000.0).status == Status::Ok);
  CHECK(e.update_stale(1000.0) == 0);
  CHECK(published().empty());
}

TEST_CASE("maintenance events: every outcome counted, nothing but an applied one changes state", "[runtime][defects]") {
  Engine e = make_engine();
  REQUIRE(feed(e, message("seg-0", 1, {0, 100, 0})) == Outcome::Applied);
  const std::int64_t t1 = kT0 + kHourUs;
  const Segment s0 = *e.find_segment("seg-0");
  CHECK(e.maintenance("seg-0", "painting", t1, 0.0) == Outcome::Malformed);
  CHECK(e.maintenance("seg-0", "", t1, 0.0) == Outcome::Malformed);
  CHECK(e.maintenance("seg-0", "tamping", 0, 0.0) == Outcome::Malformed);
  CHECK(e.maintenance("seg-0\n", "tamping", t1, 0.0) == Outcome::Malformed);
  CHECK(e.maintenance("", "tamping", t1, 0.0) == Outcome::Malformed);
  CHECK(e.maintenance("seg-9", "tamping", t1, 0.0) == Outcome::UnknownSegment);
  CHECK(e.maintenance("seg-0", "tamping", t1 + 25 * kHourUs, 0.0) == Outcome::Rejected);  // > 1 day past the newest
  CHECK(e.maintenance("seg-0", "tamping", t1 - 1, 0.0) == Outcome::OutOfOrder);            // before the last count
  CHECK(e.find_segment("seg-0")->settlement_mm == s0.settlement_mm);
  CHECK(e.maintenance_log().empty());
  // At the last count's time: applied. Then a renewal at the same time comes after it (it
  // includes a tamping); the tamping again is then older, the renewal again a duplicate.
  CHECK(e.maintenance("seg-0", "tamping", t1, 0.0) == Outcome::Applied);
  REQUIRE(feed(e, message("seg-0", 2, {0, 150, 0})) == Outcome::Applied);
  const double after = e.find_segment("seg-0")->settlement_mm[1];
  REQUIRE(after > 0.0);
  CHECK(e.maintenance("seg-0", "tamping", t1, 0.0) == Outcome::Duplicate);
  CHECK(e.maintenance("seg-0", "renewal", t1, 0.0) == Outcome::OutOfOrder);  // older than the count at t1 + 1 h
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == after);
  CHECK(e.maintenance("seg-0", "renewal", t1 + kHourUs, 0.0) == Outcome::Applied);
  CHECK(e.find_segment("seg-0")->breakage_cycles == 0.0);
  CHECK(e.maintenance("seg-0", "tamping", t1 + kHourUs, 0.0) == Outcome::OutOfOrder);
  CHECK(e.maintenance("seg-0", "renewal", t1 + kHourUs, 0.0) == Outcome::Duplicate);
  CHECK(e.maintenance_log().size() == 2);
  const Counters& m = e.maintenance_counters();
  CHECK(m.received == 14);
  CHECK(m.applied == 2);
  CHECK(m.duplicate == 2);
  CHECK(m.out_of_order == 3);
  CHECK(m.malformed == 5);
  CHECK(m.unknown_segment == 1);
  CHECK(m.rejected == 1);
  // counters() holds every message: the 2 applied load counts and the 14 events.
  const Counters& c = e.counters();
  CHECK(c.received == 16);
  CHECK(c.applied == 4);
  CHECK(c.applied + c.duplicate + c.out_of_order + c.malformed + c.unknown_segment + c.rejected == c.received);
}

TEST_CASE("a version-1 database is upgraded in place: rows kept, last maintenance identified", "[runtime][defects][store]") {
  const std::string db = test_db_path("ts_defect_v1.sqlite");
  const std::int64_t T = kT0 + 5 * kHourUs;
  const std::string t = std::to_string(T);
  v1_database(db,
              "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90) "
              "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8');"
              "INSERT INTO segments(segment_id, warning_mm, limit_mm) VALUES('seg-0', 20, 30), ('seg-1', 20, 30);"
              "INSERT INTO segment_state VALUES('seg-0', 1, 40, 40, 5.5, 7.5, 9.5, 40, 0.01, 1, 40, " + t + ", 0, " + t + ");"
              "INSERT INTO segment_state VALUES('seg-1', 1, 3, 3, 1, 1, 1, 3, 0, 1, 3, " + t + ", 0, 0);"
              "INSERT INTO maintenance VALUES('seg-0', " + std::to_string(T - kHourUs) + ", 'renewal'), "
              "('seg-0', " + t + ", 'tamping'), ('seg-0', " + t + ", 'renewal');"
              "INSERT INTO source_cursor VALUES('src-a', 'seg-0', 1, 5, 1, x'0000f041', x'2800000000000000');");
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  const Segment& s = *e.find_segment("seg-0");
  CHECK(s.axles_total == 40);
  CHECK(s.settlement_mm[1] == 7.5);
  CHECK(s.last_maintenance_kind == MaintenanceKind::Renewal);  // both kinds at T: the renewal
  CHECK(e.find_segment("seg-1")->last_maintenance_kind == MaintenanceKind::None);
  CHECK(s.last_receipt_wall_s == -1.0);  // never heard by this version: not stale
  CHECK(e.predict(s, 1e9).status == Status::Ok);
  REQUIRE(e.cursors().size() == 1);
  CHECK(e.axles(e.cursors()[0])[0] == 40);
  CHECK(e.newest_utime() == T);
  CHECK(e.maintenance("seg-0", "renewal", T, 0.0) == Outcome::Duplicate);
  CHECK(e.maintenance("seg-0", "tamping", T, 0.0) == Outcome::OutOfOrder);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == 7.5);
}

TEST_CASE("maintenance identity and last heard survive a restart", "[runtime][defects][store]") {
  const std::string db = fresh_db("ts_defect_maint_restart.sqlite", 2);
  const std::int64_t t2 = kT0 + 2 * kHourUs;
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    REQUIRE(feed_at(e, message("seg-0", 2, {0, 100, 0}), 5000.0) == Outcome::Applied);
    REQUIRE(e.maintenance("seg-0", "tamping", t2, 0.0) == Outcome::Applied);
    REQUIRE(feed_at(e, message("seg-0", 3, {0, 150, 0}), 5001.0) == Outcome::Applied);
    st.commit(e);
  }
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  const double s = e.find_segment("seg-0")->settlement_mm[1];
  REQUIRE(s > 0.0);
  CHECK(e.maintenance("seg-0", "tamping", t2, 0.0) == Outcome::Duplicate);  // the datagram again, after the restart
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == s);
  CHECK(e.find_segment("seg-0")->last_receipt_wall_s == 5001.0);
  CHECK(e.update_stale(5001.0 + 601.0) == 1);
  CHECK(e.stale_sources(5001.0 + 601.0) == 1);
  CHECK(e.stale_sources(5001.0 + 599.0) == 0);
}

namespace {
// The count of maintenance rows per segment and the segment's stored last maintenance time.
std::string maintenance_vs_state(const std::string& db) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  REQUIRE(sqlite3_prepare_v2(h,
                             "SELECT s.segment_id, s.last_maintenance_utime, s.settlement_mm, "
                             "(SELECT COUNT(*) FROM maintenance m WHERE m.segment_id = s.segment_id), "
                             "(SELECT COALESCE(MAX(utime), 0) FROM maintenance m WHERE m.segment_id = s.segment_id) "
                             "FROM segment_state s ORDER BY 1",
                             -1, &q, nullptr) == SQLITE_OK);
  std::string out;
  while (sqlite3_step(q) == SQLITE_ROW) {
    const std::int64_t last = sqlite3_column_int64(q, 1), logged = sqlite3_column_int64(q, 4);
    const int rows = sqlite3_column_int(q, 3);
    // The log and the state agree: its newest event is the state's last one, one row each.
    if (last != logged || rows != (last > 0 ? 1 : 0)) {
      out += std::string(reinterpret_cast<const char*>(sqlite3_column_text(q, 0))) + " state " + std::to_string(last) +
             " log " + std::to_string(logged) + " rows " + std::to_string(rows) + "; ";
    }
  }
  sqlite3_finalize(q);
  sqlite3_close(h);
  return out;
}
}  // namespace

TEST_CASE("defect: a crash at any point keeps a tamping and the state it reset together", "[runtime][defects][store]") {
  // The daemon's steps around a tamping that arrives while a commit is in flight, as the
  // store sees them; a "crash" after step k closes the store without committing (SQLite rolls
  // back the open transaction), for every k.
  const std::int64_t t1 = kT0 + kHourUs;
  int steps_total = -1;
  for (int crash_after = 0; crash_after != steps_total; ++crash_after) {
    const std::string db = fresh_db("ts_defect_maint_crash.sqlite", 3);
    {
      Store st(db);
      Engine e(st.load_calibration(0), Settings{});
      st.load(e);
      e.set_commit_hook(&st);
      int step = 0;
      auto run = [&](auto&& f) {
        if (step++ < crash_after) f();
      };
      for (const char* s : {"seg-0", "seg-1", "seg-2"}) run([&] { feed(e, message(s, 1, {0, 50, 0})); });
      run([&] { st.begin_commit(e); });
      run([&] { st.continue_commit(e, 1); });
      run([&] { REQUIRE(e.maintenance("seg-0", "tamping", t1, 0.0) == Outcome::Applied); });
      for (int k = 0; k < 8; ++k) run([&] { st.continue_commit(e, 1); });  // the one in flight
      run([&] { st.begin_commit(e); });  // the daemon's commit after an applied event
      for (int k = 0; k < 8; ++k) run([&] { st.continue_commit(e, 1); });
      run([&] { feed(e, message("seg-0", 2, {0, 80, 0})); });
      run([&] { st.commit(e); });
      steps_total = step + 1;
      e.set_commit_hook(nullptr);
    }
    INFO("crash after step " << crash_after);
    CHECK(maintenance_vs_state(db).empty());
  }
}

TEST_CASE("a line silent for longer than max_future_us is not locked out", "[runtime][defects]") {
  // With the newest applied utime as the only reference, restored across restarts, every count
  // after three silent days would be rejected for ever. The receipt time widens the window.
  Engine e = make_engine();
  const double t0_s = 1e-6 * static_cast<double>(kT0);
  REQUIRE(feed_at(e, message("seg-0", 1, {0, 10, 0}), t0_s + 3600.0) == Outcome::Applied);
  auto later = message("seg-0", 2, {0, 20, 0});
  later.utime = kT0 + 72 * kHourUs;                             // three days later...
  CHECK(feed_at(e, later, t0_s + 72 * 3600.0 + 60.0) == Outcome::Applied);  // ...received a minute after
  CHECK(e.maintenance("seg-0", "tamping", later.utime, t0_s + 72 * 3600.0 + 70.0) == Outcome::Applied);
  // Still rejected: more than a day past both the newest and the receipt time.
  auto far = message("seg-0", 3, {0, 30, 0});
  far.utime = later.utime + 25 * kHourUs;
  CHECK(feed_at(e, far, t0_s + 72 * 3600.0 + 80.0) == Outcome::Rejected);
  CHECK(e.maintenance("seg-0", "tamping", far.utime, t0_s + 72 * 3600.0 + 90.0) == Outcome::Rejected);
  // A receipt clock that is unset (1970) never narrows the window below the newest.
  auto next = message("seg-0", 3, {0, 30, 0});
  next.utime = later.utime + 23 * kHourUs;
  CHECK(feed_at(e, next, 5.0) == Outcome::Applied);
}
