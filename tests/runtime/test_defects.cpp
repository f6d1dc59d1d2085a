// One test per defect reported in issues 18 and 12 (section 0): each sequence as the
// independent publisher sent it, failing on the runtime before its fix.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>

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
  e.maintenance("seg-0", "tamping", kT0 + kHourUs);  // at the last count's time
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == 0.0);
  // +50 axles over the next 2.5 h.
  for (int k = 2; k <= 4; ++k) REQUIRE(feed(e, message("seg-0", k, {0, 100 + 50 * (k - 1) / 3, 0})) == Outcome::Applied);
  const Segment before = *e.find_segment("seg-0");
  REQUIRE(before.settlement_mm[1] > 0.0);
  e.maintenance("seg-0", "tamping", kT0 + kHourUs);  // the identical datagram again
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == before.settlement_mm[1]);
  // An older tamping (before the last applied count) must not erase later traffic either.
  e.maintenance("seg-0", "tamping", kT0 + 2 * kHourUs);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == before.settlement_mm[1]);
}

TEST_CASE("defect: a maintenance event with utime -1 changes nothing; every outcome is counted", "[runtime][defects]") {
  Engine e = make_engine();
  REQUIRE(feed(e, message("seg-0", 1, {0, 100, 0})) == Outcome::Applied);
  const double s = e.find_segment("seg-0")->settlement_mm[1];
  const Counters c0 = e.counters();
  e.maintenance("seg-0", "tamping", -1);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == s);
  CHECK(e.counters().received == c0.received + 1);
  CHECK(e.counters().malformed == c0.malformed + 1);
  // A valid one is counted as applied.
  e.maintenance("seg-0", "tamping", kT0 + kHourUs);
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
