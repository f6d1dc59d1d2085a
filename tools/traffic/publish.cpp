// tracksettle-traffic: publishes synthetic wayside load counts (load_count_t) over LCM, for
// demos, tests and the throughput benchmark. Segment k is seg-k, counted by source src-k; each
// message adds `axles` axles to bin (k mod n_bins) of the counter, so counts stay cumulative.
//
//   tracksettle-traffic [--url URL] [--channel TRACK_LOAD] [--segments N] [--messages M]
//                       [--axles A] [--bins B] [--boot ID] [--start-seq S] [--start-utime US]
//                       [--interval-s DT] [--rate MSG_PER_S] [--utime-now]
//                       [--maintenance SEGMENT:KIND]
// --utime-now stamps each message with the wall clock at sending (instead of the synthetic
// clock start-utime + round x interval-s), so a listener can measure publish-to-prediction
// latency (tracksettle-listen).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"

int main(int argc, char** argv) {
  std::string url = "udpm://239.255.76.67:7667?ttl=0", channel = "TRACK_LOAD", maint;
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
      else if (a == "--start-utime") start_utime = std::stoll(next());
      else if (a == "--interval-s") interval_s = std::stod(next());
      else if (a == "--rate") rate = std::stod(next());
      else if (a == "--maintenance") maint = next();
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
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::fprintf(stderr, "error: --url %s: cannot open LCM\n", url.c_str());
    return 1;
  }
  if (!maint.empty()) {
    const auto colon = maint.find(':');
    tracksettle::maintenance_event_t e;
    e.utime = start_utime;
    e.segment_id = maint.substr(0, colon);
    e.kind = colon == std::string::npos ? "tamping" : maint.substr(colon + 1);
    lc.publish("TRACK_MAINTENANCE", &e);
    return 0;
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
    lc.publish(channel, &x);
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
