// tracksettle-traffic: publishes synthetic wayside load counts (load_count_t) over LCM, for
// demos, tests and the throughput benchmark. Segment k is seg-k, counted by source src-k; each
// message adds `axles` axles to bin (k mod n_bins) of the counter, so counts stay cumulative.
//
//   tracksettle-traffic [--url URL] [--channel TRACK_LOAD] [--segments N] [--messages M]
//                       [--axles A] [--bins B] [--boot ID] [--start-seq S] [--start-utime US]
//                       [--interval-s DT] [--rate MSG_PER_S] [--utime-now]
//                       [--maintenance SEGMENT:KIND] [--measurement SEGMENT:MM[:SIGMA_MM]]
// --maintenance and --measurement publish one maintenance_event_t (TRACK_MAINTENANCE) or one
// settlement_measurement_t (TRACK_MEASUREMENT, kind geometry_car, sigma 1.5 mm unless given,
// source tracksettle-traffic) at --start-utime, and nothing else.
// --key-file FILE [--key-id ID] signs every message (runtime/README.md, "Authenticated
// messages"): a load count with the key of its source (or ID), a maintenance event or
// measurement with ID (a measurement's source_id becomes ID).
// --utime-now stamps each message with the wall clock at sending (instead of the synthetic
// clock start-utime + round x interval-s), so a listener can measure publish-to-prediction
// latency (tracksettle-listen).
//
// Timetable mode (tools/README.md): trains from a TOML timetable, or the built-in heavy haul,
// counted by wayside stations, cumulative bins per (station, segment), counter restarts:
//   tracksettle-traffic (--timetable FILE.toml | --heavy-haul) [--seed S] [--duration 2y]
//                       [--speedup X] [--start-utime US] [--record FILE.csv] [--url URL]
// Replay of a recorded timetable CSV (time,station,segment,<axle load t>...):
//   tracksettle-traffic --replay-csv FILE.csv [--speedup X] [--url URL]
// --speedup X runs the timetable's clock X times faster than real time (1 = real time, the
// default; 0 = as fast as possible). Message utime is the timetable's clock.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"
#include "tracksettle/settlement_measurement_t.hpp"
#include "auth.hpp"
#include "timefmt.hpp"
#include "timetable.hpp"

namespace {

// Publishes messages as they are, or signed in an envelope when a key ring is given.
struct Out {
  lcm::LCM& lc;
  const ts::runtime::KeyRing* ring = nullptr;
  std::string key_id;  // empty: each message's source
  std::vector<unsigned char> inner, env;
  template <class M>
  void publish(const std::string& channel, const M& m, const std::string& source) {
    if (!ring) {
      lc.publish(channel, &m);
      return;
    }
    inner.resize(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(inner.data(), 0, static_cast<int>(inner.size()));
    const std::string& id = key_id.empty() ? source : key_id;
    if (!ring->seal(id, channel, inner.data(), inner.size(), env))
      throw std::runtime_error("--key-file: no key \"" + id + "\" to sign with");
    lc.publish(channel, env.data(), static_cast<unsigned int>(env.size()));
  }
};

// Publishes timetable counts, paced to the timetable clock / speedup, optionally recording
// each passage (the increments) as a replayable CSV.
struct Pacer {
  Out& lc;
  std::string channel;
  double speedup = 1.0;
  std::int64_t first_utime = -1;
  std::chrono::steady_clock::time_point t0;
  std::ofstream* record = nullptr;
  std::map<std::pair<std::string, std::string>, std::pair<std::int64_t, std::vector<std::int64_t>>> last;
  tracksettle::load_count_t m;
  long long sent = 0;

  void operator()(const ts::traffic::Count& c) {
    if (first_utime < 0) {
      first_utime = c.utime;
      t0 = std::chrono::steady_clock::now();
      if (record) {
        *record << "time,station,segment";
        for (float a : c.axle_load_t) *record << "," << a;
        *record << "\n";
      }
    }
    if (speedup > 0) {
      std::this_thread::sleep_until(t0 + std::chrono::duration<double>(1e-6 * static_cast<double>(c.utime - first_utime) / speedup));
    }
    m.utime = c.utime;
    m.source_id = c.station;
    m.segment_id = c.segment;
    m.boot_id = c.boot_id;
    m.seq = c.seq;
    m.n_bins = static_cast<int32_t>(c.axle_load_t.size());
    m.axle_load_t = c.axle_load_t;
    m.axles_cumulative = c.axles;
    m.speed_kmh = c.speed_kmh;
    lc.publish(channel, m, m.source_id);
    ++sent;
    if (record) write_increment(c);
  }
  void write_increment(const ts::traffic::Count& c) {
    auto& [boot, prev] = last[{c.station, c.segment}];
    if (boot != c.boot_id) prev.assign(c.axles.size(), 0);  // a restart: counts from zero
    boot = c.boot_id;
    *record << c.utime << "," << c.station << "," << c.segment;
    for (std::size_t k = 0; k < c.axles.size(); ++k) *record << "," << c.axles[k] - prev[k];
    *record << "\n";
    prev = c.axles;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string url = "udpm://239.255.76.67:7667?ttl=0", channel = "TRACK_LOAD", maint, measured;
  std::string timetable, replay, record, duration = "1d", key_file, key_id;
  bool heavy = false, start_given = false;
  double speedup = 1.0;
  long long seed = -1;
  long long segments = 10, messages = 100, axles = 4, bins = 3, boot = 1, start_seq = 1;
  long long start_utime = 1767225600000000LL;  // 2026-01-01T00:00:00Z
  double interval_s = 600.0, rate = 0.0;
  bool utime_now = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "error: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--url") url = next();
      else if (a == "--channel") channel = next();
      else if (a == "--segments") segments = std::stoll(next());
      else if (a == "--messages") messages = std::stoll(next());
      else if (a == "--axles") axles = std::stoll(next());
      else if (a == "--bins") bins = std::stoll(next());
      else if (a == "--boot") boot = std::stoll(next());
      else if (a == "--start-seq") start_seq = std::stoll(next());
      else if (a == "--start-utime") {
        start_utime = std::stoll(next());
        start_given = true;
      }
      else if (a == "--timetable") timetable = next();
      else if (a == "--heavy-haul") heavy = true;
      else if (a == "--replay-csv") replay = next();
      else if (a == "--record") record = next();
      else if (a == "--duration") duration = next();
      else if (a == "--speedup") speedup = std::stod(next());
      else if (a == "--seed") seed = std::stoll(next());
      else if (a == "--help" || a == "-h") {
        std::printf("usage: see the header of tools/traffic/publish.cpp and tools/README.md\n"
                    "  synthetic: [--segments N] [--messages M] [--axles A] [--bins B] [--boot ID] [--start-seq S]\n"
                    "             [--start-utime US] [--interval-s DT] [--rate MSG_PER_S] [--utime-now]\n"
                    "  timetable: (--timetable FILE.toml | --heavy-haul) [--seed S] [--duration 2y] [--speedup X]\n"
                    "             [--start-utime US] [--record FILE.csv]\n"
                    "  replay:    --replay-csv FILE.csv [--speedup X]\n"
                    "  all:       [--url URL] [--channel TRACK_LOAD] [--maintenance SEGMENT:KIND]\n"
                    "             [--measurement SEGMENT:MM[:SIGMA_MM]] [--key-file FILE [--key-id ID]]\n");
        return 0;
      }
      else if (a == "--interval-s") interval_s = std::stod(next());
      else if (a == "--rate") rate = std::stod(next());
      else if (a == "--maintenance") maint = next();
      else if (a == "--measurement") measured = next();
      else if (a == "--key-file") key_file = next();
      else if (a == "--key-id") key_id = next();
      else if (a == "--utime-now") utime_now = true;
      else {
        std::fprintf(stderr, "error: unknown argument %s (see the header of tools/traffic/publish.cpp)\n", a.c_str());
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "error: %s: expected a number\n", a.c_str());
      return 2;
    }
  }
  if (segments < 1 || messages < 0 || axles < 0 || bins < 1 || bins > 32) {
    std::fprintf(stderr, "error: need segments >= 1, messages >= 0, axles >= 0, 1 <= bins <= 32\n");
    return 2;
  }
  lcm::LCM lcm_out(url);
  if (!lcm_out.good()) {
    std::fprintf(stderr, "error: --url %s: cannot open LCM\n", url.c_str());
    return 1;
  }
  ts::runtime::KeyRing ring;
  Out lc{lcm_out, nullptr, key_id, {}, {}};
  if (!key_file.empty()) {
    try {
      ring = ts::runtime::KeyRing::load(key_file);
    } catch (const ts::runtime::KeyError& e) {
      std::fprintf(stderr, "error: --key-file: %s\n", e.what());
      return 2;
    }
    lc.ring = &ring;
    if (!key_id.empty() && !ring.find(key_id)) {
      std::fprintf(stderr, "error: --key-id %s: no such key in %s\n", key_id.c_str(), key_file.c_str());
      return 2;
    }
  }
  if (lc.ring && key_id.empty() && (!maint.empty() || !measured.empty())) {
    std::fprintf(stderr, "error: --key-id: needed to sign a maintenance event or measurement\n");
    return 2;
  }
  if (!timetable.empty() || heavy || !replay.empty()) {
    if ((!timetable.empty()) + heavy + (!replay.empty()) > 1) {
      std::fprintf(stderr, "error: --timetable, --heavy-haul and --replay-csv exclude each other\n");
      return 2;
    }
    if (!(speedup >= 0.0)) {
      std::fprintf(stderr, "error: --speedup: must be >= 0 (0 = as fast as possible)\n");
      return 2;
    }
    double duration_s = 0.0;
    if (const std::string e = ts::planning::parse_duration(duration, duration_s); !e.empty()) {
      std::fprintf(stderr, "error: --duration: %s\n", e.c_str());
      return 2;
    }
    std::ofstream rec;
    Pacer pace{lc, channel, speedup, -1, {}, nullptr, {}, {}, 0};
    if (!record.empty()) {
      rec.open(record);
      if (!rec) {
        std::fprintf(stderr, "error: --record %s: cannot write\n", record.c_str());
        return 2;
      }
      pace.record = &rec;
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      if (!replay.empty()) {
        ts::traffic::replay_csv(replay, std::ref(pace));
      } else {
        ts::traffic::Timetable tt = heavy ? ts::traffic::heavy_haul() : ts::traffic::load_timetable(timetable);
        if (seed >= 0) tt.seed = static_cast<std::uint64_t>(seed);
        const std::int64_t start = start_given ? start_utime : ts::planning::now_utime();
        ts::traffic::run_timetable(tt, start, duration_s, std::ref(pace));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "tracksettle-traffic: %lld messages in %.3f s\n", pace.sent, secs);
    return 0;
  }
  if (!maint.empty()) {
    const auto colon = maint.find(':');
    tracksettle::maintenance_event_t e;
    e.utime = start_utime;
    e.segment_id = maint.substr(0, colon);
    e.kind = colon == std::string::npos ? "tamping" : maint.substr(colon + 1);
    lc.publish("TRACK_MAINTENANCE", e, key_id);
    return 0;
  }
  if (!measured.empty()) {
    tracksettle::settlement_measurement_t g;
    const auto c1 = measured.find(':');
    const auto c2 = c1 == std::string::npos ? c1 : measured.find(':', c1 + 1);
    try {
      if (c1 == std::string::npos) throw std::invalid_argument("no value");
      g.settlement_mm = std::stod(measured.substr(c1 + 1, c2 == std::string::npos ? std::string::npos : c2 - c1 - 1));
      g.sigma_mm = c2 == std::string::npos ? 1.5 : std::stod(measured.substr(c2 + 1));
    } catch (const std::exception&) {
      std::fprintf(stderr, "error: --measurement %s: expected SEGMENT:MM or SEGMENT:MM:SIGMA_MM\n", measured.c_str());
      return 2;
    }
    g.utime = start_utime;
    g.segment_id = measured.substr(0, c1);
    g.source_id = key_id.empty() ? "tracksettle-traffic" : key_id;
    g.kind = "geometry_car";
    lc.publish("TRACK_MEASUREMENT", g, g.source_id);
    return 0;
  }
  if (lc.ring && key_id.empty()) {
    for (long long k = 0; k < segments; ++k) {
      if (!ring.find("src-" + std::to_string(k))) {
        std::fprintf(stderr, "error: --key-file %s: no key \"src-%lld\" for source src-%lld (or give --key-id)\n",
                     key_file.c_str(), k, k);
        return 2;
      }
    }
  }
  std::vector<tracksettle::load_count_t> m(static_cast<std::size_t>(segments));
  for (long long k = 0; k < segments; ++k) {
    auto& x = m[static_cast<std::size_t>(k)];
    x.source_id = "src-" + std::to_string(k);
    x.segment_id = "seg-" + std::to_string(k);
    x.boot_id = boot;
    x.n_bins = static_cast<int32_t>(bins);
    for (long long b = 0; b < bins; ++b) x.axle_load_t.push_back(static_cast<float>(20.0 + 5.0 * static_cast<double>(b)));
    x.axles_cumulative.assign(static_cast<std::size_t>(bins), 0);
    x.speed_kmh = 80.0f;
  }
  const auto t0 = std::chrono::steady_clock::now();
  long long sent = 0;
  for (long long n = 0; n < messages; ++n) {
    auto& x = m[static_cast<std::size_t>(n % segments)];
    const long long round = n / segments;
    x.utime = utime_now ? std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::system_clock::now().time_since_epoch()).count()
                        : start_utime + static_cast<long long>(interval_s * 1e6) * (round + start_seq - 1);
    x.seq = start_seq + round;
    x.axles_cumulative[static_cast<std::size_t>((n % segments) % bins)] = axles * (round + start_seq);
    lc.publish(channel, x, x.source_id);
    ++sent;
    if (rate > 0.0) {
      std::this_thread::sleep_until(t0 + std::chrono::duration<double>(static_cast<double>(sent) / rate));
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "tracksettle-traffic: %lld messages in %.3f s (%.0f msg/s)\n", sent, secs,
               secs > 0 ? static_cast<double>(sent) / secs : 0.0);
  return 0;
}
