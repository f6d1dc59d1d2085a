// The engine as an adversary uses it: seeded random interleavings of valid, duplicated,
// reordered, restarted (boot_id), absurd and crafted load counts, maintenance events and
// settlement measurements from
// several sources on several segments, with commits in flight and restarts (engine and SQLite
// store closed and reopened) at random points. Checked against a reference model of the rules
// in runtime/README.md written here from the README alone (it calls nothing of the engine's),
// and against an engine that ran the same stream without a restart.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "fixtures.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

using namespace ts::runtime;
using namespace ts::runtime::test;

namespace {

constexpr std::int64_t kT0 = 1767225600000000LL;
constexpr std::int64_t kSecondUs = 1000000LL;
constexpr std::int64_t kDayUs = 86400LL * kSecondUs;
constexpr int kSegments = 4;  // seg-0 .. seg-3 registered; seg-4 is not
constexpr int kSources = 5;
__extension__ using Wide = __int128;

// ---- The reference model: runtime/README.md's rules, directly. ----

// The calibration of fresh_db(): log law S = a + b ln N (S = a N below N = 1) on the P10, P50
// and P90 curves, load exponent 1: F = (q / q_ref)^1 = axle_t / 30 t.
constexpr std::array<double, 3> kA = {1.5, 2.0, 2.5}, kB = {1.2, 1.5, 1.8};
double law(std::size_t b, double n) { return n <= 0.0 ? 0.0 : n < 1.0 ? kA[b] * n : kA[b] + kB[b] * std::log(n); }
double law_inverse(std::size_t b, double s) { return s <= 0.0 ? 0.0 : s < kA[b] ? s / kA[b] : std::exp((s - kA[b]) / kB[b]); }

struct RefCounts {
  std::map<Outcome, std::int64_t> by;
  std::int64_t received = 0;
  void add(Outcome o) {
    ++received;
    ++by[o];
  }
};

struct RefSegment {
  bool registered = false;
  std::int64_t axles = 0, last_utime = 0, maint_utime = 0;
  int maint_rank = 0;  // 0 none, 1 tamping, 2 renewal (a renewal at the same utime comes later)
  int maint_applied = 0;
  std::array<double, 3> s{};
  double breakage = 0.0;
  // Traffic rate and load factor, moving averages in message time (README, "Model").
  double rate = 0.0, pending = 0.0, mean_factor = 1.0, factor_weight = 0.0;
  // Measured settlement: the posterior's sums (README, "Measured settlement").
  std::int64_t meas_utime = 0;
  int meas_n = 0, meas_applied = 0;
  double info_a = 0.0, info_b = 0.0;
};

struct RefCursor {
  std::int64_t boot = 0, seq = 0;
  std::vector<float> loads;
  std::vector<std::int64_t> axles;
};

struct Reference {
  std::map<std::string, RefSegment> seg;
  std::map<std::pair<std::string, std::string>, RefCursor> cur;
  std::map<std::string, double> heard;  // source -> wall time of its last applied count
  std::int64_t newest = 0;
  RefCounts all, maint, meas;

  static bool good_id(const std::string& id) {
    if (id.empty() || id.size() > 63) return false;
    for (unsigned char c : id)
      if (c < 0x20 || c == 0x7f) return false;
    return true;
  }
  // More than a day (max_future_us) past both the newest applied utime and the receipt time.
  // (Nothing applied yet: no limit.)
  bool future(std::int64_t utime, double now) const {
    return newest > 0 && utime - std::max(newest, static_cast<std::int64_t>(now * 1e6)) > kDayUs;
  }

  Outcome load(const tracksettle::load_count_t& m, double now) {
    const Outcome o = classify_and_apply(m, now);
    all.add(o);
    return o;
  }
  Outcome classify_and_apply(const tracksettle::load_count_t& m, double now) {
    const std::size_t n = static_cast<std::size_t>(std::max(0, m.n_bins));
    bool ok = good_id(m.source_id) && good_id(m.segment_id) && m.n_bins >= 1 && m.n_bins <= 32 && m.utime > 0 &&
              m.seq >= 0 && m.boot_id >= 0 && std::isfinite(m.speed_kmh) && m.speed_kmh >= 0 && m.speed_kmh <= 1000;
    for (std::size_t k = 0; ok && k < n; ++k) {
      const float a = m.axle_load_t[k];
      ok = std::isfinite(a) && a > 0 && a <= 80 && m.axles_cumulative[k] >= 0 && (k == 0 || a > m.axle_load_t[k - 1]);
    }
    if (!ok) return Outcome::Malformed;
    auto sit = seg.find(m.segment_id);
    if (sit == seg.end() || !sit->second.registered) return Outcome::UnknownSegment;
    if (future(m.utime, now)) return Outcome::Rejected;
    RefSegment& s = sit->second;
    const auto key = std::make_pair(m.source_id, m.segment_id);
    auto cit = cur.find(key);
    std::vector<std::int64_t> base(n, 0);
    if (cit != cur.end()) {
      const RefCursor& c = cit->second;
      if (m.boot_id < c.boot) return Outcome::OutOfOrder;
      if (m.boot_id == c.boot) {
        if (m.seq == c.seq) return Outcome::Duplicate;
        if (m.seq < c.seq) return Outcome::OutOfOrder;
        if (n != c.loads.size()) return Outcome::Rejected;
        for (std::size_t k = 0; k < n; ++k) {
          if (m.axle_load_t[k] != c.loads[k] || m.axles_cumulative[k] < c.axles[k]) return Outcome::Rejected;
          base[k] = c.axles[k];
        }
      }
    }
    Wide total = 0;  // wide enough for 32 bins of int64: no overflow to reason about
    for (std::size_t k = 0; k < n; ++k) total += m.axles_cumulative[k] - base[k];
    if (total > 100000) return Outcome::Rejected;  // max_axles_per_message
    // Applied: each bin's cycles at F = axle_t / 30 harden every curve: F s(s^-1(S/F) + n).
    double cycles = 0.0, factor_cycles = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::int64_t d = m.axles_cumulative[k] - base[k];
      if (d <= 0) continue;
      const double F = m.axle_load_t[k] / 30.0;
      for (std::size_t b = 0; b < 3; ++b) s.s[b] = F * law(b, law_inverse(b, s.s[b] / F) + static_cast<double>(d));
      s.breakage += static_cast<double>(d) * F;
      cycles += static_cast<double>(d);
      factor_cycles += static_cast<double>(d) * F;
    }
    s.axles += static_cast<std::int64_t>(total);
    traffic(s, m.utime, cycles, factor_cycles);
    s.last_utime = std::max(s.last_utime, m.utime);
    newest = std::max(newest, m.utime);
    cur[key] = RefCursor{m.boot_id, m.seq, m.axle_load_t, m.axles_cumulative};
    heard[m.source_id] = now;
    return Outcome::Applied;
  }

  // The cycles of (last_utime, utime] over its length, averaged with a time constant of a day;
  // cycles at an unchanged utime wait for the next one; the first count starts the clock.
  static void traffic(RefSegment& s, std::int64_t utime, double cycles, double factor_cycles) {
    if (s.last_utime > 0 && utime > s.last_utime) {
      const double dt = 1e-6 * static_cast<double>(utime - s.last_utime), keep = std::exp(-dt / 86400.0);
      const double inst = (s.pending + cycles) / dt;
      s.rate = s.rate == 0.0 ? inst : inst + keep * (s.rate - inst);
      s.pending = 0.0;
      s.factor_weight *= keep;
    } else if (s.last_utime > 0) {
      s.pending += cycles;
    }
    if (cycles > 0.0) {
      s.mean_factor = (s.mean_factor * s.factor_weight + factor_cycles) / (s.factor_weight + cycles);
      s.factor_weight += cycles;
    }
  }

  Outcome measurement(const tracksettle::settlement_measurement_t& m, double now) {
    const Outcome o = classify_and_apply(m, now);
    all.add(o);
    meas.add(o);
    return o;
  }
  Outcome classify_and_apply(const tracksettle::settlement_measurement_t& m, double now) {
    const bool kind = m.kind == "geometry_car" || m.kind == "levelling" || m.kind == "sensor";
    if (!good_id(m.segment_id) || !good_id(m.source_id) || !kind || m.utime <= 0) return Outcome::Malformed;
    if (!(m.settlement_mm >= -100.0 && m.settlement_mm <= 1000.0 && m.sigma_mm >= 0.01 && m.sigma_mm <= 100.0))
      return Outcome::Malformed;  // also NaN
    auto sit = seg.find(m.segment_id);
    if (sit == seg.end() || !sit->second.registered) return Outcome::UnknownSegment;
    if (future(m.utime, now)) return Outcome::Rejected;
    RefSegment& s = sit->second;
    if (m.utime == s.meas_utime) return Outcome::Duplicate;
    if (m.utime < s.meas_utime || m.utime < s.maint_utime) return Outcome::OutOfOrder;
    // The forecast (P50, theta = 1) at the measurement's time: before the newest count, the
    // cycles counted since then at the traffic rate come off the P50 curve.
    double f = s.s[1];
    if (m.utime < s.last_utime && s.rate > 0.0 && s.s[1] > 0.0) {
      const double n = law_inverse(1, s.s[1] / s.mean_factor) - s.rate * 1e-6 * static_cast<double>(s.last_utime - m.utime);
      f = n > 0.0 ? s.mean_factor * law(1, n) : 0.0;
    }
    s.info_a += f * f / (m.sigma_mm * m.sigma_mm);
    s.info_b += f * m.settlement_mm / (m.sigma_mm * m.sigma_mm);
    ++s.meas_n;
    ++s.meas_applied;
    s.meas_utime = m.utime;
    newest = std::max(newest, m.utime);
    return Outcome::Applied;
  }

  Outcome maintenance(const tracksettle::maintenance_event_t& e, double now) {
    const Outcome o = classify_and_apply(e, now);
    all.add(o);
    maint.add(o);
    return o;
  }
  Outcome classify_and_apply(const tracksettle::maintenance_event_t& e, double now) {
    const int rank = e.kind == "tamping" ? 1 : e.kind == "renewal" ? 2 : 0;
    if (!good_id(e.segment_id) || rank == 0 || e.utime <= 0) return Outcome::Malformed;
    auto sit = seg.find(e.segment_id);
    if (sit == seg.end() || !sit->second.registered) return Outcome::UnknownSegment;
    if (future(e.utime, now)) return Outcome::Rejected;
    RefSegment& s = sit->second;
    if (e.utime == s.maint_utime && rank == s.maint_rank) return Outcome::Duplicate;
    if (std::make_pair(e.utime, rank) < std::make_pair(s.maint_utime, s.maint_rank) || e.utime < s.last_utime)
      return Outcome::OutOfOrder;
    s.s = {0.0, 0.0, 0.0};
    if (rank == 2) {  // renewal: new ballast, the posterior back to the prior
      s.breakage = 0.0;
      s.meas_n = 0;
      s.info_a = s.info_b = 0.0;
    }
    s.maint_utime = e.utime;
    s.maint_rank = rank;
    ++s.maint_applied;
    newest = std::max(newest, e.utime);
    return Outcome::Applied;
  }
  int stale_sources(double now) const {
    int n = 0;
    for (const auto& [src, t] : heard) n += now - t > 600.0;  // stale_after_s
    return n;
  }
};

// ---- The stream. ----

struct Stream {
  std::mt19937_64 rng;
  std::int64_t clock = kT0;
  struct Counter {
    std::int64_t boot = 1, seq = 0;
    std::vector<float> loads;
    std::vector<std::int64_t> axles;
  };
  std::map<std::pair<int, int>, Counter> counters;
  std::vector<tracksettle::load_count_t> sent;          // for duplicates and reordering
  std::vector<tracksettle::maintenance_event_t> sent_m;
  std::vector<tracksettle::settlement_measurement_t> sent_g;

  explicit Stream(std::uint64_t seed) : rng(seed) {}
  std::int64_t uniform(std::int64_t lo, std::int64_t hi) { return std::uniform_int_distribution<std::int64_t>(lo, hi)(rng); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < p; }

  std::vector<float> random_bins() {
    static const std::array<float, 6> levels = {10.f, 20.f, 25.f, 30.f, 36.f, 40.f};
    std::vector<float> out;
    for (float l : levels)
      if (chance(0.5)) out.push_back(l);
    if (out.empty()) out.push_back(levels[static_cast<std::size_t>(uniform(0, 5))]);
    return out;
  }
  Counter& counter(int src, int seg) {
    Counter& c = counters[{src, seg}];
    if (c.loads.empty()) {
      c.loads = random_bins();
      c.axles.assign(c.loads.size(), 0);
    }
    return c;
  }
  // The next genuine count of (src, seg): time moves on 0-30 min, the source's clock lags by up
  // to 10 min, each bin gains 0-60 axles, and sometimes a message is lost (seq gap).
  tracksettle::load_count_t next_count(int src, int seg) {
    Counter& c = counter(src, seg);
    clock += uniform(0, 1800) * kSecondUs;
    c.seq += chance(0.2) ? uniform(2, 4) : 1;
    for (auto& a : c.axles) a += uniform(0, 60);
    tracksettle::load_count_t m;
    m.utime = clock - uniform(0, 600) * kSecondUs;
    m.source_id = "src-" + std::to_string(src);
    m.boot_id = c.boot;
    m.seq = c.seq;
    m.segment_id = "seg-" + std::to_string(seg);
    m.n_bins = static_cast<std::int32_t>(c.loads.size());
    m.axle_load_t = c.loads;
    m.axles_cumulative = c.axles;
    m.speed_kmh = static_cast<float>(uniform(0, 160));
    sent.push_back(m);
    return m;
  }
  // The source restarts: a new boot_id, counters from zero, maybe other bins.
  void restart_source(int src, int seg) {
    Counter& c = counter(src, seg);
    c.boot += uniform(1, 3);
    c.seq = 0;
    if (chance(0.5)) c.loads = random_bins();
    c.axles.assign(c.loads.size(), 0);
  }
  // An absurd or crafted variant of a genuine count (the counter itself does not move on).
  tracksettle::load_count_t corrupt(tracksettle::load_count_t m) {
    const std::size_t n = m.axle_load_t.size();
    switch (uniform(0, 15)) {
      case 0: m.axle_load_t[0] = NAN; break;
      case 1: m.axle_load_t[n - 1] = 500.f; break;                        // > max_axle_t
      case 2: m.axles_cumulative[0] = -1; break;
      case 3: m.speed_kmh = INFINITY; break;
      case 4: m.axles_cumulative[n - 1] += 1000000; break;                 // jump > max_axles_per_message
      case 5: m.axles_cumulative[0] -= 5; m.seq += 1; break;              // down within the boot
      case 6: m.axle_load_t[0] -= 1.f; m.seq += 1; break;                 // changed bins
      case 7:                                                              // overflowing sum
        m.axle_load_t = {20.f, 30.f};
        m.axles_cumulative = {std::int64_t{1} << 62, std::int64_t{1} << 62};
        m.n_bins = 2;
        m.boot_id += 1000;
        break;
      case 8: m.source_id += "\nseg-0"; break;                            // control characters in ids
      case 9: m.segment_id = "b\n" + m.segment_id; break;
      case 10: m.source_id += '\x7f'; break;
      case 11: m.source_id = std::string(64, 's'); break;                  // too long
      case 12: m.segment_id = "seg-" + std::to_string(kSegments); break;    // not registered
      case 13: m.utime += 2 * kDayUs; m.seq += 1000; break;               // far in the future
      case 14: m.utime = chance(0.5) ? 0 : -5; break;
      default:
        m.n_bins = 0;
        m.axle_load_t.clear();
        m.axles_cumulative.clear();
        break;
    }
    return m;
  }
  // A copy of one of the last few events (a repeated datagram, or an older one).
  tracksettle::maintenance_event_t recent_maintenance() {
    const std::int64_t n = static_cast<std::int64_t>(sent_m.size());
    return sent_m[static_cast<std::size_t>(uniform(std::max<std::int64_t>(0, n - 4), n - 1))];
  }
  tracksettle::maintenance_event_t maintenance() {
    tracksettle::maintenance_event_t e;
    e.segment_id = "seg-" + std::to_string(uniform(0, kSegments - 1));
    e.kind = chance(0.7) ? "tamping" : "renewal";
    e.utime = clock - (chance(0.3) ? uniform(0, 7200) * kSecondUs : 0);  // sometimes older than counts
    switch (uniform(0, 9)) {
      case 0: e.utime = -1; break;
      case 1: e.kind = "painting"; break;
      case 2: e.segment_id = "seg-" + std::to_string(kSegments); break;
      case 3: e.segment_id += "\n"; break;
      case 4: e.utime += 3 * kDayUs; break;
      default: break;
    }
    sent_m.push_back(e);
    return e;
  }

  // A measurement: mostly genuine (taken up to 2 h before now, so sometimes before counts
  // already applied), sometimes absurd or crafted.
  tracksettle::settlement_measurement_t measurement() {
    tracksettle::settlement_measurement_t m;
    m.segment_id = "seg-" + std::to_string(uniform(0, kSegments - 1));
    m.utime = clock - uniform(0, 7200) * kSecondUs;
    m.settlement_mm = std::uniform_real_distribution<double>(-2.0, 40.0)(rng);
    m.sigma_mm = std::uniform_real_distribution<double>(0.3, 3.0)(rng);
    m.source_id = "car-" + std::to_string(uniform(0, 2));
    m.kind = std::array<const char*, 3>{"geometry_car", "levelling", "sensor"}[static_cast<std::size_t>(uniform(0, 2))];
    switch (uniform(0, 14)) {
      case 0: m.settlement_mm = NAN; break;
      case 1: m.sigma_mm = 0.0; break;
      case 2: m.settlement_mm = 1e9; break;
      case 3: m.sigma_mm = INFINITY; break;
      case 4: m.kind = "drone"; break;
      case 5: m.source_id += "\n"; break;
      case 6: m.segment_id = "seg-" + std::to_string(kSegments); break;
      case 7: m.utime += 3 * kDayUs; break;
      case 8: m.utime = chance(0.5) ? 0 : -7; break;
      case 9: m.utime -= 3 * kDayUs; break;  // before a maintenance event, or the last measurement
      default: break;
    }
    sent_g.push_back(m);
    return m;
  }
  tracksettle::settlement_measurement_t recent_measurement() {
    const std::int64_t n = static_cast<std::int64_t>(sent_g.size());
    return sent_g[static_cast<std::size_t>(uniform(std::max<std::int64_t>(0, n - 4), n - 1))];
  }
};

std::vector<unsigned char> encode_any(const auto& m) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

void add(Counters& sum, const Counters& c) {
  sum.received += c.received;
  sum.applied += c.applied;
  sum.duplicate += c.duplicate;
  sum.out_of_order += c.out_of_order;
  sum.malformed += c.malformed;
  sum.unknown_segment += c.unknown_segment;
  sum.rejected += c.rejected;
}

void check_counts(const Counters& c, const RefCounts& r) {
  auto at = [&](Outcome o) { return r.by.count(o) ? r.by.at(o) : 0; };
  CHECK(c.received == r.received);
  CHECK(c.applied == at(Outcome::Applied));
  CHECK(c.duplicate == at(Outcome::Duplicate));
  CHECK(c.out_of_order == at(Outcome::OutOfOrder));
  CHECK(c.malformed == at(Outcome::Malformed));
  CHECK(c.unknown_segment == at(Outcome::UnknownSegment));
  CHECK(c.rejected == at(Outcome::Rejected));
}

// A settlement as the reference computes it: the same closed forms, evaluated through other
// code (Law::value/inverse there, the formulas above here); a few ulps of exp/log round-off
// per hardening step over a few thousand steps stays far below 1e-12 relative.
bool near(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b)); }

// The daemon's part: an engine on a store, with the hook for the incremental commit.
struct Daemon {
  std::unique_ptr<Store> store;
  std::unique_ptr<Engine> engine;
  Counters past, past_maint, past_meas;  // of earlier lifetimes (counters are not stored)
  explicit Daemon(const std::string& db) { open(db); }
  void open(const std::string& db) {
    store = std::make_unique<Store>(db);
    engine = std::make_unique<Engine>(store->load_calibration(0), Settings{});
    store->load(*engine);
    engine->enable_audit(65536);
    engine->set_commit_hook(store.get());
  }
  void restart(const std::string& db) {  // a clean stop (as on SIGTERM) and a start
    store->commit(*engine);
    add(past, engine->counters());
    add(past_maint, engine->maintenance_counters());
    add(past_meas, engine->measurement_counters());
    engine->set_commit_hook(nullptr);
    engine.reset();
    store.reset();
    open(db);
  }
  Counters total() const {
    Counters c = past;
    add(c, engine->counters());
    return c;
  }
  Counters total_maint() const {
    Counters c = past_maint;
    add(c, engine->maintenance_counters());
    return c;
  }
  Counters total_meas() const {
    Counters c = past_meas;
    add(c, engine->measurement_counters());
    return c;
  }
};

std::int64_t query(const std::string& db, const std::string& sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, sql.c_str(), -1, &q, nullptr) == SQLITE_OK);
  const std::int64_t v = sqlite3_step(q) == SQLITE_ROW ? sqlite3_column_int64(q, 0) : -1;
  sqlite3_finalize(q);
  sqlite3_close(h);
  return v;
}

}  // namespace

TEST_CASE("adversarial streams with restarts end like the reference model and an uninterrupted engine",
          "[runtime][adversarial]") {
  const std::uint64_t seed = GENERATE(1u, 2u, 3u);
  INFO("seed " << seed);
  const std::string db = fresh_db(("ts_adversarial_" + std::to_string(seed) + ".sqlite").c_str(), kSegments);
  Daemon d(db);
  Engine plain(log_calibration(1.0), Settings{});  // no store, never restarted
  {
    Engine tmp(Store(db).load_calibration(0), Settings{});
    plain = std::move(tmp);
  }
  for (int k = 0; k < kSegments; ++k) {
    Segment s;
    s.id = "seg-" + std::to_string(k);
    s.warning_mm = 20.0;
    s.limit_mm = 30.0;
    plain.add_segment(s);
  }
  Reference ref;
  for (int k = 0; k < kSegments; ++k) ref.seg["seg-" + std::to_string(k)].registered = true;
  Stream gen(seed);
  const int kMessages = 6000;
  int restarts = 0, in_flight_msgs = 0;
  std::map<Outcome, int> seen;
  double now = 0.0;  // the receipt time (wall clock, Unix s): a minute after the stream's clock
  int silences = 0;
  for (int i = 0; i < kMessages; ++i) {
    now = 1e-6 * static_cast<double>(gen.clock) + 60.0;
    const double action = std::uniform_real_distribution<double>(0.0, 1.0)(gen.rng);
    if (action > 0.997) {  // every source silent for three days (a line closed, or the daemon down)
      gen.clock += 3 * kDayUs;
      ++silences;
      continue;
    }
    if (action < 0.10) {  // maintenance event (or a copy of an earlier one)
      const tracksettle::maintenance_event_t e =
          gen.chance(0.3) && !gen.sent_m.empty() ? gen.recent_maintenance() : gen.maintenance();
      const auto buf = encode_any(e);
      MaintenanceEvent me;
      REQUIRE(decode_maintenance(buf.data(), buf.size(), me));
      const Outcome expect = ref.maintenance(e, now);
      ++seen[expect];
      CHECK(d.engine->maintenance(me.segment_id, me.kind, me.utime, now) == expect);
      CHECK(plain.maintenance(me.segment_id, me.kind, me.utime, now) == expect);
      // As the daemon does: an applied event is committed at once.
      if (expect == Outcome::Applied) d.store->commit(*d.engine);
      continue;
    }
    if (action < 0.18 && action >= 0.15) {  // a settlement measurement (or a copy of an earlier one)
      const tracksettle::settlement_measurement_t g =
          gen.chance(0.3) && !gen.sent_g.empty() ? gen.recent_measurement() : gen.measurement();
      const auto buf = encode_any(g);
      Measurement mg;
      REQUIRE(decode_measurement(buf.data(), buf.size(), mg));
      const Outcome expect = ref.measurement(g, now);
      ++seen[expect];
      CHECK(d.engine->measure(mg, now) == expect);
      CHECK(plain.measure(mg, now) == expect);
      if (expect == Outcome::Applied) d.store->commit(*d.engine);  // as the daemon does
      continue;
    }
    if (action < 0.12) {  // restart of engine and store
      d.restart(db);
      ++restarts;
      continue;
    }
    if (action < 0.15) {  // a commit starts, or goes on a few rows
      if (!d.store->commit_in_flight()) d.store->begin_commit(*d.engine);
      d.store->continue_commit(*d.engine, static_cast<std::size_t>(gen.uniform(1, 3)));
      in_flight_msgs += d.store->commit_in_flight();
      continue;
    }
    const int src = static_cast<int>(gen.uniform(0, kSources - 1)), seg = static_cast<int>(gen.uniform(0, kSegments - 1));
    tracksettle::load_count_t m;
    if (action < 0.25 && !gen.sent.empty()) {
      m = gen.sent[static_cast<std::size_t>(gen.uniform(std::max<std::int64_t>(0, static_cast<std::int64_t>(gen.sent.size()) - 60),
                                                        static_cast<std::int64_t>(gen.sent.size()) - 1))];
    } else if (action < 0.31) {
      gen.restart_source(src, seg);
      m = gen.next_count(src, seg);
    } else if (action < 0.40) {
      m = gen.corrupt(gen.next_count(src, seg));
      gen.sent.pop_back();
      // The genuine count stays unsent; its counter still moved on (a lost message).
    } else {
      m = gen.next_count(src, seg);
    }
    const auto buf = encode_any(m);
    LoadCount lc;
    const Outcome expect = ref.load(m, now);
    ++seen[expect];
    if (decode_load_count(buf.data(), buf.size(), lc)) {
      CHECK(d.engine->apply(lc, now) == expect);
      CHECK(plain.apply(lc, now) == expect);
    } else {
      CHECK(expect == Outcome::Malformed);
      d.engine->count_malformed();
      plain.count_malformed();
    }
  }
  d.restart(db);  // and a last one, so the final state is the stored one
  Engine& e = *d.engine;
  // The stream exercised every outcome, and the restarts and commits in flight happened.
  for (Outcome o : {Outcome::Applied, Outcome::Duplicate, Outcome::OutOfOrder, Outcome::Malformed,
                    Outcome::UnknownSegment, Outcome::Rejected})
    CHECK(seen[o] > 10);
  CHECK(ref.maint.by[Outcome::Applied] > 10);
  CHECK(ref.maint.by[Outcome::Duplicate] > 5);
  CHECK(ref.maint.by[Outcome::OutOfOrder] > 5);
  CHECK(ref.meas.by[Outcome::Applied] > 25);
  CHECK(ref.meas.by[Outcome::Duplicate] > 5);
  CHECK(ref.meas.by[Outcome::OutOfOrder] > 5);
  CHECK(ref.meas.by[Outcome::Malformed] > 20);
  CHECK(restarts > 20);
  CHECK(silences > 5);
  CHECK(in_flight_msgs > 20);
  // Counters: the reference's, summed over the restarted engine's lifetimes, and the plain one's.
  check_counts(d.total(), ref.all);
  check_counts(d.total_maint(), ref.maint);
  check_counts(d.total_meas(), ref.meas);
  check_counts(plain.measurement_counters(), ref.meas);
  check_counts(plain.counters(), ref.all);
  CHECK(e.newest_utime() == ref.newest);
  CHECK(plain.newest_utime() == ref.newest);
  for (const double t : {now, now + 300.0, now + 900.0}) {
    CHECK(e.stale_sources(t) == ref.stale_sources(t));
    CHECK(plain.stale_sources(t) == ref.stale_sources(t));
  }
  for (int k = 0; k < kSegments; ++k) {
    const std::string id = "seg-" + std::to_string(k);
    INFO(id);
    const RefSegment& r = ref.seg[id];
    const Segment& s = *e.find_segment(id);
    const Segment& p = *plain.find_segment(id);
    CHECK(s.axles_total == r.axles);
    for (std::size_t b = 0; b < 3; ++b) CHECK(near(s.settlement_mm[b], r.s[b]));
    CHECK(near(s.breakage_cycles, r.breakage));
    CHECK(s.last_utime == r.last_utime);
    CHECK(s.last_maintenance_utime == r.maint_utime);
    CHECK(static_cast<int>(s.last_maintenance_kind) == r.maint_rank);
    CHECK(near(s.rate_cycles_per_s, r.rate));
    CHECK(near(s.mean_factor, r.mean_factor));
    CHECK(s.last_measurement_utime == r.meas_utime);
    CHECK(s.posterior.measurements == r.meas_n);
    CHECK(near(s.posterior.info_a, r.info_a));
    CHECK(near(s.posterior.info_b, r.info_b));
    CHECK(s.posterior.measurements == p.posterior.measurements);
    CHECK(s.posterior.info_a == p.posterior.info_a);
    CHECK(s.posterior.info_b == p.posterior.info_b);
    CHECK(s.posterior.theta == p.posterior.theta);
    CHECK(s.last_measurement_utime == p.last_measurement_utime);
    // The restarted engine and the uninterrupted one: the same state, bit for bit.
    CHECK(s.axles_total == p.axles_total);
    CHECK(s.settlement_mm == p.settlement_mm);
    CHECK(s.breakage_cycles == p.breakage_cycles);
    CHECK(s.rate_cycles_per_s == p.rate_cycles_per_s);
    CHECK(s.mean_factor == p.mean_factor);
    CHECK(s.factor_weight == p.factor_weight);
    CHECK(s.pending_cycles == p.pending_cycles);
    CHECK(s.last_utime == p.last_utime);
    CHECK(s.last_receipt_wall_s == p.last_receipt_wall_s);
    CHECK(s.last_maintenance_utime == p.last_maintenance_utime);
    CHECK(s.last_maintenance_kind == p.last_maintenance_kind);
    // What is stored agrees with itself: the audited increments add up to the axles, one
    // maintenance row per applied event.
    CHECK(query(db, "SELECT COALESCE(SUM(axles), 0) FROM audit WHERE segment_id = '" + id + "'") == r.axles);
    CHECK(query(db, "SELECT COUNT(*) FROM maintenance WHERE segment_id = '" + id + "'") == r.maint_applied);
    CHECK(query(db, "SELECT COUNT(*) FROM measurement WHERE segment_id = '" + id + "'") == r.meas_applied);
  }
  // Cursors: the same counters in all three.
  CHECK(e.cursors().size() == ref.cur.size());
  CHECK(plain.cursors().size() == ref.cur.size());
  for (const Cursor& c : e.cursors()) {
    const auto it = ref.cur.find({c.source_id, c.segment_id});
    REQUIRE(it != ref.cur.end());
    CHECK(c.boot_id == it->second.boot);
    CHECK(c.seq == it->second.seq);
    REQUIRE(static_cast<std::size_t>(c.n_bins) == it->second.axles.size());
    for (int k = 0; k < c.n_bins; ++k) CHECK(e.axles(c)[k] == it->second.axles[static_cast<std::size_t>(k)]);
  }
  d.engine->set_commit_hook(nullptr);
}
