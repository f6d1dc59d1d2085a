// The runtime: message fingerprints, validation and counting, strain hardening, decoding of
// hostile bytes, LCM (memq) round trip, SQLite persistence, no allocation per message.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <sqlite3.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "auth.hpp"
#include "fixtures.hpp"
#include "tracksettle/settlement_measurement_t.hpp"
#include "decode.hpp"
#include "engine.hpp"
#include "store.hpp"
#include "udpm.hpp"
#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"
#include "tracksettle/runtime_status_t.hpp"
#include "tracksettle/settlement_prediction_t.hpp"

// Counting allocator: every operator new in this binary bumps the counter. (GCC cannot see
// that this operator new is malloc-based, hence the pragma.) Not under AddressSanitizer, which
// brings its own operator new and checks that new/delete pairs match (tools/test.sh --sanitize;
// the Release build counts).
static std::atomic<long long> g_allocs{0};
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCountingAllocations = false;
#else
constexpr bool kCountingAllocations = true;
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

using namespace ts::runtime;
using namespace ts::runtime::test;


TEST_CASE("message fingerprints are pinned", "[runtime][msgs]") {
  // A change here breaks every publisher in the field: add a new type instead.
  CHECK(static_cast<std::uint64_t>(tracksettle::load_count_t::getHash()) == 0x5e107e75086d77dbULL);
  CHECK(static_cast<std::uint64_t>(tracksettle::settlement_prediction_t::getHash()) == 0xcc620eb9be6184f9ULL);
  CHECK(static_cast<std::uint64_t>(tracksettle::maintenance_event_t::getHash()) == 0xd19c46835c1c7a87ULL);
  CHECK(static_cast<std::uint64_t>(tracksettle::runtime_status_t::getHash()) == 0x9d524de969ae1b77ULL);
  CHECK(static_cast<std::uint64_t>(tracksettle::settlement_measurement_t::getHash()) == 0x3555e9469f0c416dULL);
}

TEST_CASE("the hand decoder agrees with lcm-gen and rejects hostile bytes", "[runtime][decode]") {
  const auto m = message("seg-0", 3, {5, 6, 7});
  const auto buf = encode(m);
  LoadCount lc;
  REQUIRE(decode_load_count(buf.data(), buf.size(), lc));
  CHECK(lc.utime == m.utime);
  CHECK(lc.source_id == "src-a");
  CHECK(lc.segment_id == "seg-0");
  CHECK(lc.n_bins == 3);
  CHECK(lc.axles[2] == 7);
  CHECK(lc.axle_load_t[1] == 30.0f);
  // Every truncation fails, as does a trailing byte.
  for (std::size_t n = 0; n < buf.size(); ++n) CHECK_FALSE(decode_load_count(buf.data(), n, lc));
  auto longer = buf;
  longer.push_back(0);
  CHECK_FALSE(decode_load_count(longer.data(), longer.size(), lc));
  // Random bytes and random corruptions never crash and (almost surely) fail; counted malformed.
  Engine e = make_engine();
  std::mt19937_64 rng(42);
  int decoded = 0;
  for (int t = 0; t < 20000; ++t) {
    std::vector<unsigned char> junk = buf;
    if (t % 2) {
      junk.resize(rng() % 200);
      for (auto& b : junk) b = static_cast<unsigned char>(rng());
    } else {
      for (int k = 0; k < 3; ++k) junk[rng() % junk.size()] = static_cast<unsigned char>(rng());
    }
    if (decode_load_count(junk.data(), junk.size(), lc)) {
      ++decoded;
      e.apply(lc, 0.0);  // a corrupted count that still decodes must be validated, not crash
    }
  }
  // Whatever decoded was classified exactly once, and nothing invalid reached the state.
  // (A corrupted boot_id or seq can legitimately start or advance a counter, so the totals
  // themselves are not predictable; their validity is.)
  const Counters& k = e.counters();
  REQUIRE(decoded > 0);  // some corruptions (of counts, say) still decode
  CHECK(k.applied + k.duplicate + k.out_of_order + k.malformed + k.unknown_segment + k.rejected == k.received);
  CHECK(e.segments().size() == 2);  // unknown segments are never created
  for (const Segment& s : e.segments()) {
    CHECK(s.axles_total >= 0);
    for (double v : s.settlement_mm) CHECK((std::isfinite(v) && v >= 0.0));
    CHECK(std::isfinite(s.rate_cycles_per_s));
  }
  // Layout: hash 8 | utime 8 | source_id: length 4 at 16, "src-a\0" at 20 | boot 8 | seq 8 |
  // segment_id: length 4 at 42, "seg-0\0" at 46 | n_bins 4 at 52 | ...
  auto bad = buf;
  bad[19] = 0xff;  // source_id length 255: runs past the end
  CHECK_FALSE(decode_load_count(bad.data(), bad.size(), lc));
  bad = buf;
  bad[16] = 0x80;  // negative string length
  CHECK_FALSE(decode_load_count(bad.data(), bad.size(), lc));
  bad = buf;
  bad[25] = 'x';  // source_id without its terminating NUL
  CHECK_FALSE(decode_load_count(bad.data(), bad.size(), lc));
  bad = buf;
  bad[52] = 0xff;  // negative n_bins
  CHECK_FALSE(decode_load_count(bad.data(), bad.size(), lc));
  bad = buf;
  bad[0] ^= 1;  // another type's fingerprint
  CHECK_FALSE(decode_load_count(bad.data(), bad.size(), lc));
}

TEST_CASE("duplicates, out-of-order, resets, unknown segments and bad values change nothing", "[runtime]") {
  Engine e = make_engine();
  CHECK(feed(e, message("seg-0", 1, {10, 0, 0})) == Outcome::Applied);
  const Segment s1 = *e.find_segment("seg-0");
  CHECK(s1.axles_total == 10);
  CHECK(feed(e, message("seg-0", 1, {10, 0, 0})) == Outcome::Duplicate);
  CHECK(feed(e, message("seg-0", 3, {10, 5, 0})) == Outcome::Applied);
  CHECK(feed(e, message("seg-0", 2, {10, 2, 0})) == Outcome::OutOfOrder);  // older: ignored
  CHECK(e.find_segment("seg-0")->axles_total == 15);
  // A lost message loses nothing: seq 4 skipped, seq 5 carries the cumulative count.
  CHECK(feed(e, message("seg-0", 5, {12, 5, 1})) == Outcome::Applied);
  CHECK(e.find_segment("seg-0")->axles_total == 18);
  // Counter reset: a new boot_id starts from zero; an older boot_id is out of order.
  CHECK(feed(e, message("seg-0", 1, {3, 0, 0}, 2)) == Outcome::Applied);
  CHECK(e.find_segment("seg-0")->axles_total == 21);
  CHECK(feed(e, message("seg-0", 9, {99, 0, 0}, 1)) == Outcome::OutOfOrder);
  // Counts going down within a boot, or changed bins, are rejected.
  CHECK(feed(e, message("seg-0", 2, {2, 0, 0}, 2)) == Outcome::Rejected);
  CHECK(feed(e, message("seg-0", 3, {4, 0, 0}, 2, {20.0f, 31.0f, 36.0f})) == Outcome::Rejected);
  CHECK(feed(e, message("seg-9", 1, {1, 0, 0})) == Outcome::UnknownSegment);
  const double before = e.find_segment("seg-0")->settlement_mm[1];
  CHECK(feed(e, message("seg-0", 4, {4, 0, 0}, 2, {20.0f, NAN, 36.0f})) == Outcome::Malformed);
  CHECK(feed(e, message("seg-0", 4, {4, 0, 0}, 2, {20.0f, 30.0f, 500.0f})) == Outcome::Malformed);
  CHECK(feed(e, message("seg-0", 4, {4, -1, 0}, 2)) == Outcome::Malformed);
  CHECK(feed(e, message("seg-0", 4, {4, 0, 1000000000}, 2)) == Outcome::Rejected);  // absurd jump
  auto nan_speed = message("seg-0", 4, {4, 0, 0}, 2);
  nan_speed.speed_kmh = NAN;
  CHECK(feed(e, nan_speed) == Outcome::Malformed);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == before);
  CHECK(e.find_segment("seg-0")->axles_total == 21);
  const Counters& c = e.counters();
  CHECK(c.received == 15);
  CHECK(c.applied == 4);
  CHECK(c.duplicate == 1);
  CHECK(c.out_of_order == 2);
  CHECK(c.rejected == 3);
  CHECK(c.unknown_segment == 1);
  CHECK(c.malformed == 4);
}

TEST_CASE("strain hardening matches a hand-computed two-load sequence", "[runtime]") {
  // Log law s(N) = 2 + 1.5 ln N (mm), F = (q/q_ref)^1 with q proportional to the axle load
  // (30 t <-> 420 kPa). 100 axles at 30 t (F = 1) from S = 0: S1 = 2 + 1.5 ln 100.
  // Then 100 axles at 36 t (F = 1.2): N* = exp((S1/1.2 - 2)/1.5), S2 = 1.2 (2 + 1.5 ln(N* + 100)).
  Engine e = make_engine(1.0);
  REQUIRE(feed(e, message("seg-0", 1, {0, 100, 0})) == Outcome::Applied);
  const double S1 = 2.0 + 1.5 * std::log(100.0);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == Approx(S1).epsilon(1e-12));
  REQUIRE(feed(e, message("seg-0", 2, {0, 100, 100})) == Outcome::Applied);
  const double n_star = std::exp((S1 / 1.2 - 2.0) / 1.5);
  const double S2 = 1.2 * (2.0 + 1.5 * std::log(n_star + 100.0));
  const Segment& s = *e.find_segment("seg-0");
  CHECK(s.settlement_mm[1] == Approx(S2).epsilon(1e-12));
  // Equivalent cycles at the reference load: s(N_eq) = S2.
  CHECK(e.equivalent_cycles(s) == Approx(std::exp((S2 - 2.0) / 1.5)).epsilon(1e-12));
  // Breakage on cycles weighted by the load factor: 100 + 1.2 x 100.
  CHECK(e.predict(s, 0.0).breakage == Approx(0.1 * 220.0 / (1e4 + 220.0)).epsilon(1e-12));
  // Band ordering.
  CHECK(s.settlement_mm[0] < s.settlement_mm[1]);
  CHECK(s.settlement_mm[2] > s.settlement_mm[1]);
  // Tamping resets the settlement since tamping, not the breakage.
  const std::int64_t t2 = message("seg-0", 2, {}).utime;  // at the last count's time
  REQUIRE(e.maintenance("seg-0", "tamping", t2, 0.0) == Outcome::Applied);
  CHECK(e.find_segment("seg-0")->settlement_mm[1] == 0.0);
  CHECK(e.predict(*e.find_segment("seg-0"), 0.0).breakage > 0.0);
  CHECK(e.maintenance("seg-0", "painting", t2, 0.0) == Outcome::Malformed);
}

TEST_CASE("time to the limit follows the traffic rate in message time", "[runtime]") {
  Engine e = make_engine(1.0);
  // 1000 axles per hour at 30 t on seg-1, for 10 hours of message time.
  for (int k = 1; k <= 10; ++k) REQUIRE(feed(e, message("seg-1", k, {0, 1000 * k, 0})) == Outcome::Applied);
  const Segment& s = *e.find_segment("seg-1");
  CHECK(s.rate_cycles_per_s == Approx(1000.0 / 3600.0).epsilon(1e-9));
  const Prediction p = e.predict(s, 0.0);
  // P50: s(N_lim) = 30 mm -> N_lim = exp((30 - 2)/1.5); remaining / rate.
  const double n_lim = std::exp(28.0 / 1.5);
  const double secs = (n_lim - 10000.0) / (1000.0 / 3600.0);
  CHECK(static_cast<double>(p.limit_p50_utime - s.last_utime) == Approx(secs * 1e6).epsilon(1e-9));
  CHECK(p.limit_p10_utime < p.limit_p50_utime);  // the P90 settlement curve gets there first
  // P10 curve: N_lim = exp((30 - 1.5)/1.2) = 2.1e10 cycles, ~2,400 years at this rate: beyond
  // the 50-year horizon, so -1.
  CHECK(p.limit_p90_utime == -1);
  CHECK(p.status == Status::Ok);
}

TEST_CASE("no heap allocation per message once warmed up", "[runtime]") {
  Engine e = make_engine();
  e.reserve_cursors(16);
  e.enable_audit(8192);  // the audit log and the changed-segment list too
  std::vector<std::vector<unsigned char>> bufs;
  for (int k = 1; k <= 200; ++k) bufs.push_back(encode(message(k % 2 ? "seg-0" : "seg-1", k, {k, 2 * k, 0})));
  LoadCount lc;
  // Warm-up: the first message of each (source, segment) creates its cursor.
  for (int k = 0; k < 2; ++k) {
    REQUIRE(decode_load_count(bufs[static_cast<std::size_t>(k)].data(), bufs[static_cast<std::size_t>(k)].size(), lc));
    e.apply(lc, 0.0);
  }
  const long long before = g_allocs.load();
  for (std::size_t k = 2; k < bufs.size(); ++k) {
    REQUIRE(decode_load_count(bufs[k].data(), bufs[k].size(), lc));
    CHECK(e.apply(lc, 0.0) == Outcome::Applied);
  }
  if (kCountingAllocations) {
    CHECK(g_allocs.load() - before == 0);
  } else {
    WARN("allocations not counted under AddressSanitizer");
  }
  CHECK(e.audit().size() == 200);
  CHECK(e.changed().size() == 2);
  // Measurements: decoded in place, assimilated on a stack grid, logged in a preallocated entry.
  std::vector<std::vector<unsigned char>> mbufs;
  for (int k = 1; k <= 100; ++k) {
    tracksettle::settlement_measurement_t m;
    m.utime = 1767225600000000LL + 200 * 3600000000LL + k;
    m.segment_id = k % 2 ? "seg-0" : "seg-1";
    m.settlement_mm = 10.0 + 0.01 * k;
    m.sigma_mm = 1.5;
    m.source_id = "car-1";
    m.kind = "geometry_car";
    std::vector<unsigned char> b(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    mbufs.push_back(std::move(b));
  }
  const long long before_m = g_allocs.load();
  for (std::size_t k = 0; k < mbufs.size(); ++k) {
    Measurement m;
    REQUIRE(decode_measurement(mbufs[k].data(), mbufs[k].size(), m));
    CHECK(e.measure(m, 0.0) == Outcome::Applied);
    e.measurement_log().clear();  // as each commit does (the daemon commits after each one)
  }
  if (kCountingAllocations) CHECK(g_allocs.load() - before_m == 0);
  // Authenticated messages: opening an envelope (key lookup by a view, the key's HMAC state
  // copied on the stack) allocates nothing either.
  KeyRing ring;
  Key k;
  k.id = "src-a";
  k.bytes.fill(42);
  ring.add(k);
  const auto env = seal(k, "TRACK_LOAD", bufs[5].data(), bufs[5].size());
  const long long before_a = g_allocs.load();
  for (int i = 0; i < 100; ++i) {
    const unsigned char* p = nullptr;
    std::size_t n = 0;
    std::string_view id;
    CHECK(ring.open("TRACK_LOAD", env.data(), env.size(), p, n, id) == AuthResult::Ok);
  }
  if (kCountingAllocations) CHECK(g_allocs.load() - before_a == 0);
}

namespace {
struct Sink {
  Engine* e;
  void on_load(const lcm::ReceiveBuffer* rb, const std::string&) {
    LoadCount lc;
    if (decode_load_count(rb->data, rb->data_size, lc)) e->apply(lc, 0.0); else e->count_malformed();
  }
};
}  // namespace

TEST_CASE("load counts over LCM memq:// reach the engine", "[runtime][lcm]") {
  lcm::LCM lc("memq://");
  REQUIRE(lc.good());
  Engine e = make_engine();
  Sink sink{&e};
  lc.subscribe("TRACK_LOAD", &Sink::on_load, &sink);
  for (int k = 1; k <= 5; ++k) {
    auto m = message("seg-0", k, {k, 0, 0});
    lc.publish("TRACK_LOAD", &m);
  }
  lc.publish("TRACK_LOAD", "garbage", 7);
  while (lc.handleTimeout(0) > 0) {
  }
  CHECK(e.counters().applied == 5);
  CHECK(e.counters().malformed == 1);
  CHECK(e.find_segment("seg-0")->axles_total == 5);
}

TEST_CASE("udpm URLs and LCM datagrams are parsed, hostile ones rejected", "[runtime][udpm]") {
  using ts::runtime::Datagram;
  ts::runtime::UdpmAddress a;
  std::string why;
  REQUIRE(ts::runtime::parse_udpm_url("udpm://239.255.76.67:7701?ttl=0&recv_buf_size=1048576", a, why));
  CHECK(a.group == "239.255.76.67");
  CHECK(a.port == 7701);
  CHECK(a.recv_buf_size == 1048576);
  REQUIRE(ts::runtime::parse_udpm_url("udpm://", a, why));  // LCM's defaults
  CHECK(a.port == 7667);
  CHECK_FALSE(ts::runtime::parse_udpm_url("memq://", a, why));
  CHECK_FALSE(ts::runtime::parse_udpm_url("udpm://10.0.0.1:7667", a, why));  // not multicast
  CHECK(why.find("multicast") != std::string::npos);
  CHECK_FALSE(ts::runtime::parse_udpm_url("udpm://239.255.76.67:99999", a, why));
  CHECK_FALSE(ts::runtime::parse_udpm_url("udpm://239.255.76.67:7667?colour=blue", a, why));
  CHECK_FALSE(ts::runtime::parse_udpm_url("udpm://239.255.76.67:x", a, why));
  // A short message as LCM sends it: "LC02", sequence number, channel, NUL, payload.
  const std::uint8_t dg[] = {'L', 'C', '0', '2', 0, 0, 0, 7, 'T', 'R', 'A', 'C', 'K', 0, 1, 2, 3};
  std::string_view ch;
  const std::uint8_t* pl = nullptr;
  std::size_t n = 0;
  REQUIRE(ts::runtime::parse_datagram(dg, sizeof dg, ch, pl, n) == Datagram::Message);
  CHECK(ch == "TRACK");
  CHECK(n == 3);
  CHECK(pl[0] == 1);
  // Every truncation either still parses inside the buffer or is rejected; fragments and other
  // magic numbers are not messages.
  for (std::size_t k = 0; k < sizeof dg; ++k) {
    const Datagram d = ts::runtime::parse_datagram(dg, k, ch, pl, n);
    if (d == Datagram::Message) CHECK(pl + n <= dg + k);
    else CHECK(k < 14);
  }
  std::uint8_t frag[32] = {'L', 'C', '0', '3'};
  CHECK(ts::runtime::parse_datagram(frag, sizeof frag, ch, pl, n) == Datagram::Fragment);
  std::uint8_t junk[32] = {'X', 'Y'};
  CHECK(ts::runtime::parse_datagram(junk, sizeof junk, ch, pl, n) == Datagram::NotLcm);
  std::mt19937 rng(3);
  for (int t = 0; t < 20000; ++t) {
    std::uint8_t r[64];
    for (auto& b : r) b = static_cast<std::uint8_t>(rng());
    if (t % 2) std::memcpy(r, "LC02", 4);
    const std::size_t len = rng() % sizeof r;
    if (ts::runtime::parse_datagram(r, len, ch, pl, n) == Datagram::Message) CHECK(pl + n <= r + len);
  }
}

TEST_CASE("the direct udpm reader receives what LCM publishes on loopback", "[runtime][udpm]") {
  // Skipped (with a warning) where multicast on loopback is not available.
  const std::string url = "udpm://239.255.76.67:" + std::to_string(7800 + std::random_device{}() % 90) + "?ttl=0";
  ts::runtime::UdpmAddress a;
  std::string why;
  REQUIRE(ts::runtime::parse_udpm_url(url, a, why));
  auto rx = std::make_unique<ts::runtime::UdpmReceiver>(a);
  lcm::LCM lc(url);
  REQUIRE(lc.good());
  Engine e = make_engine();
  for (int k = 1; k <= 50; ++k) {
    auto m = message("seg-0", k, {k, 0, 0});
    lc.publish("TRACK_LOAD", &m);
  }
  lc.publish("OTHER_CHANNEL", "ignored", 7);
  lc.publish("TRACK_LOAD", "garbage", 7);
  int seen = 0, bad = 0, other = 0;
  for (int tries = 0; tries < 100 && seen + other < 52; ++tries) {
    rx->drain(
        [&](std::string_view ch, const void* p, std::size_t n) {
          if (ch != "TRACK_LOAD") {
            ++other;
            return;
          }
          ++seen;
          LoadCount lc2;
          if (decode_load_count(p, n, lc2)) e.apply(lc2, 0.0); else e.count_malformed();
        },
        [&] { ++bad; }, 4);
    usleep(10000);
  }
  if (seen == 0) {
    WARN("no datagrams on " << url << ": multicast on loopback unavailable, skipped");
    return;
  }
  CHECK(seen == 51);
  CHECK(other == 1);
  CHECK(bad == 0);
  CHECK(e.counters().applied == 50);
  CHECK(e.counters().malformed == 1);
  CHECK(e.find_segment("seg-0")->axles_total == 50);
}

TEST_CASE("state and cursors survive a restart through SQLite", "[runtime][store]") {
  const std::string db = test_db_path("ts_runtime_store.sqlite");
  {
    Store st(db);
    CHECK_THROWS_WITH(st.load_calibration(0), Catch::Contains("no calibration"));
    st.exec("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, "
            "load_exponent, breakage_law, breakage_params) VALUES(7, '2026-12-13T00:00:00Z', 'log', "
            "'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 1.0, 'breakage_hyperbolic', 'B_inf=0.1 N_h=1e4')");
    st.exec("INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-0', 'L1', 20, 30), "
            "('seg-1', 'L1', 20, 30)");
  }
  Engine live = make_engine();
  {
    Store st(db);
    const Calibration cal = st.load_calibration(0);
    CHECK(cal.id == 7);
    CHECK(cal.settlement[1].p[1] == 1.5);
    Engine e(cal, Settings{});
    st.load(e);
    REQUIRE(e.segments().size() == 2);
    for (int k = 1; k <= 4; ++k) {
      feed(e, message("seg-0", k, {0, 3 * k, 0}));
      feed(live, message("seg-0", k, {0, 3 * k, 0}));
    }
    st.commit(e);
    // Applied after the last commit: lost by a crash here...
    feed(e, message("seg-0", 5, {0, 20, 0}));
  }
  // ...and recovered exactly, because counts are cumulative: the restarted runtime sees the
  // next message's full increment.
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  CHECK(e.find_segment("seg-0")->axles_total == 12);
  CHECK(feed(e, message("seg-0", 4, {0, 12, 0})) == Outcome::Duplicate);
  feed(e, message("seg-0", 6, {0, 21, 0}));
  feed(live, message("seg-0", 5, {0, 20, 0}));
  feed(live, message("seg-0", 6, {0, 21, 0}));
  CHECK(e.find_segment("seg-0")->axles_total == live.find_segment("seg-0")->axles_total);
  // At one load level, strain hardening is exact under re-batching: F s(s^-1(S/F) + n1 + n2)
  // is F s(N* + n1 + n2) either way, so the two differ only by the round-off of exp/log in the
  // inverse (a few ulps; 1e-12 relative). (Mixed load levels merged across a crash are
  // hardened bin by bin, which is not exact; see runtime/README.md.)
  for (std::size_t b = 0; b < 3; ++b) {
    CHECK(e.find_segment("seg-0")->settlement_mm[b] ==
          Approx(live.find_segment("seg-0")->settlement_mm[b]).epsilon(1e-12));
  }
  // A schema from the future is refused.
  st.exec("PRAGMA user_version=99");
  CHECK_THROWS_WITH(Store(db), Catch::Contains("newer than this runtime"));
}

TEST_CASE("audit log: every applied increment is stored with the state it produced, and v1 migrates", "[runtime][store]") {
  const std::string db = test_db_path("ts_runtime_audit.sqlite");
  // A version-1 database as the first release wrote it, with a calibration and segments.
  v1_database(db, "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
                  "VALUES(3, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 1.0);"
                  "INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-0', 'L1', 20, 30), ('seg-1', 'L1', 20, 30);");
  Store st(db);  // migrates 1 -> 2 -> 3, keeping what was stored
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  REQUIRE(e.segments().size() == 2);
  e.enable_audit(8192);
  feed(e, message("seg-0", 1, {2, 0, 0}));
  feed(e, message("seg-0", 2, {5, 1, 0}));
  feed(e, message("seg-0", 2, {5, 1, 0}));  // duplicate: not applied, not audited
  feed(e, message("seg-1", 1, {0, 0, 7}));
  st.commit(e);
  CHECK(e.audit().empty());
  sqlite3_stmt* q = nullptr;
  REQUIRE(sqlite3_prepare_v2(st.handle(), "SELECT segment_id, seq, axles, settlement_mm FROM audit ORDER BY rowid", -1, &q, nullptr) ==
          SQLITE_OK);
  std::vector<std::tuple<std::string, std::int64_t, std::int64_t, double>> rows;
  while (sqlite3_step(q) == SQLITE_ROW)
    rows.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(q, 0)), sqlite3_column_int64(q, 1),
                      sqlite3_column_int64(q, 2), sqlite3_column_double(q, 3));
  sqlite3_finalize(q);
  REQUIRE(rows.size() == 3);
  CHECK(std::get<0>(rows[0]) == "seg-0");
  CHECK(std::get<2>(rows[0]) == 2);
  CHECK(std::get<1>(rows[1]) == 2);
  CHECK(std::get<2>(rows[1]) == 4);  // 5 + 1 cumulative minus 2 before
  CHECK(std::get<3>(rows[1]) == e.find_segment("seg-0")->settlement_mm[1]);
  CHECK(std::get<0>(rows[2]) == "seg-1");
  CHECK(std::get<2>(rows[2]) == 7);
  CHECK(e.audit_overflow() == 0);
  REQUIRE(sqlite3_prepare_v2(st.handle(), "PRAGMA user_version", -1, &q, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(q) == SQLITE_ROW);
  CHECK(sqlite3_column_int(q, 0) == Store::kSchemaVersion);
  sqlite3_finalize(q);
  CHECK(st.load_calibration(0).id == 3);
}

TEST_CASE("incremental commit: the transaction holds the state of the moment it began", "[runtime][store]") {
  const std::string db = fresh_db("ts_runtime_incremental.sqlite", 3);
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  e.enable_audit(8192);
  e.set_commit_hook(&st);
  for (const char* s : {"seg-0", "seg-1", "seg-2"}) feed(e, message(s, 1, {4, 0, 0}));
  st.begin_commit(e);
  CHECK_FALSE(st.continue_commit(e, 1));  // one row written, five to go
  // Applied while the commit is in flight: their rows are written unchanged first.
  feed(e, message("seg-0", 2, {9, 0, 0}));
  feed(e, message("seg-2", 2, {6, 0, 0}));
  CHECK(e.segments()[0].dirty);
  // Another reader sees nothing of the open transaction.
  auto read = [&](const char* sql) {
    sqlite3* other = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &other) == SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    REQUIRE(sqlite3_prepare_v2(other, sql, -1, &q, nullptr) == SQLITE_OK);
    std::string out;
    while (sqlite3_step(q) == SQLITE_ROW) {
      for (int c = 0; c < sqlite3_column_count(q); ++c) out += std::string(reinterpret_cast<const char*>(sqlite3_column_text(q, c))) + " ";
      out += ";";
    }
    sqlite3_finalize(q);
    sqlite3_close(other);
    return out;
  };
  CHECK(read("SELECT COUNT(*) FROM segment_state") == "0 ;");
  while (!st.continue_commit(e, 1)) {
  }
  // Exactly the state when the commit began: 4 axles each, seq 1, three audit rows.
  CHECK(read("SELECT segment_id, axles_total FROM segment_state ORDER BY 1") == "seg-0 4 ;seg-1 4 ;seg-2 4 ;");
  CHECK(read("SELECT segment_id, seq FROM source_cursor ORDER BY 2, 1") == "seg-0 1 ;seg-1 1 ;seg-2 1 ;");
  CHECK(read("SELECT COUNT(*), SUM(axles) FROM audit") == "3 12 ;");
  CHECK(e.audit().size() == 2);  // the two applied meanwhile wait for the next commit
  st.commit(e);
  CHECK(read("SELECT segment_id, axles_total FROM segment_state ORDER BY 1") == "seg-0 9 ;seg-1 4 ;seg-2 6 ;");
  CHECK(read("SELECT segment_id, seq FROM source_cursor ORDER BY 1") == "seg-0 2 ;seg-1 1 ;seg-2 2 ;");
  CHECK(read("SELECT COUNT(*), SUM(axles) FROM audit") == "5 19 ;");
  e.set_commit_hook(nullptr);
}

TEST_CASE("a counter restarted with more bins gets room for them, and bins survive a restart", "[runtime][store]") {
  const std::string db = fresh_db("ts_runtime_bins.sqlite", 1);
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    CHECK(feed(e, message("seg-0", 1, {2, 3, 4})) == Outcome::Applied);
    // The station restarts (boot 2) reporting five bins: counts start again from zero.
    CHECK(feed(e, message("seg-0", 1, {1, 1, 1, 1, 6}, 2, {10.f, 20.f, 30.f, 36.f, 40.f})) == Outcome::Applied);
    CHECK(e.find_segment("seg-0")->axles_total == 9 + 10);
    const Cursor& c = e.cursors()[0];
    REQUIRE(c.n_bins == 5);
    CHECK(e.loads(c)[4] == 40.f);
    CHECK(e.axles(c)[4] == 6);
    // Same boot, five bins, counts going up: applied against the stored five.
    CHECK(feed(e, message("seg-0", 2, {1, 1, 1, 2, 6}, 2, {10.f, 20.f, 30.f, 36.f, 40.f})) == Outcome::Applied);
    CHECK(e.find_segment("seg-0")->axles_total == 20);
    st.commit(e);
  }
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  REQUIRE(e.cursors().size() == 1);
  const Cursor& c = e.cursors()[0];
  CHECK(c.n_bins == 5);
  CHECK(e.loads(c)[0] == 10.f);
  CHECK(e.axles(c)[3] == 2);
  CHECK(feed(e, message("seg-0", 2, {1, 1, 1, 2, 6}, 2, {10.f, 20.f, 30.f, 36.f, 40.f})) == Outcome::Duplicate);
}
