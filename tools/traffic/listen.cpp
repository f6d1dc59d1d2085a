// tracksettle-listen: a tap on the runtime's output. Prints the predictions as they arrive (or
// only a summary), and at the end: how many predictions, their latency (receipt time minus the
// prediction's utime, which is the newest applied load count's utime, so it is the publish-to-
// prediction latency when the publisher stamps the wall clock, e.g. tracksettle-traffic
// --utime-now), and the daemon's last status counters.
//
//   tracksettle-listen [--url URL] [--channel TRACK_SETTLEMENT] [--status-channel TRACKSETTLE_STATUS]
//                      [--seconds S] [--summary]
// Stops after S seconds (default: until SIGINT/SIGTERM). Summary on stdout as key=value lines.
#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "tracksettle/runtime_status_t.hpp"
#include "tracksettle/settlement_prediction_t.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t unix_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

struct Tap {
  bool summary = false;
  std::vector<double> latency_us;
  long long predictions = 0;
  tracksettle::runtime_status_t last{};
  bool have_status = false;

  void on_prediction(const lcm::ReceiveBuffer*, const std::string&, const tracksettle::settlement_prediction_t* p) {
    const std::int64_t now = unix_us();
    ++predictions;
    if (latency_us.size() < latency_us.capacity()) latency_us.push_back(static_cast<double>(now - p->utime));
    if (!summary) {
      std::printf("%s axles=%lld S=%.3f mm [%.3f, %.3f] B=%.4f limit=%.1f mm status=%d\n", p->segment_id.c_str(),
                  static_cast<long long>(p->axles_total), p->settlement_mm, p->settlement_p10_mm, p->settlement_p90_mm,
                  p->breakage, p->limit_mm, static_cast<int>(p->status));
    }
  }
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const tracksettle::runtime_status_t* s) {
    last = *s;
    have_status = true;
  }
};

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

int main(int argc, char** argv) {
  std::string url = "udpm://239.255.76.67:7667?ttl=0", channel = "TRACK_SETTLEMENT", status_channel = "TRACKSETTLE_STATUS";
  double seconds = 0.0;
  Tap tap;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--summary") {
      tap.summary = true;
    } else if ((a == "--url" || a == "--channel" || a == "--status-channel" || a == "--seconds") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--url") url = v;
      else if (a == "--channel") channel = v;
      else if (a == "--status-channel") status_channel = v;
      else {
        char* end = nullptr;
        seconds = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !(seconds >= 0.0)) {
          std::fprintf(stderr, "error: --seconds %s: expected a number >= 0\n", v.c_str());
          return 2;
        }
      }
    } else {
      std::fprintf(stderr, "error: unknown or incomplete argument %s (see the header of tools/traffic/listen.cpp)\n",
                   a.c_str());
      return 2;
    }
  }
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::fprintf(stderr, "error: --url %s: cannot open LCM\n", url.c_str());
    return 2;
  }
  tap.latency_us.reserve(20'000'000);
  lc.subscribe(channel, &Tap::on_prediction, &tap)->setQueueCapacity(100000);
  lc.subscribe(status_channel, &Tap::on_status, &tap);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  pollfd pfd{lc.getFileno(), POLLIN, 0};
  while (!g_stop && (seconds == 0.0 || std::chrono::steady_clock::now() < t_end)) {
    if (poll(&pfd, 1, 50) > 0) {
      while (lc.handleTimeout(0) > 0) {
      }
    }
  }
  std::printf("predictions=%lld\n", tap.predictions);
  std::printf("latency_p50_us=%.0f\nlatency_p99_us=%.0f\nlatency_max_us=%.0f\n", percentile(tap.latency_us, 0.50),
              percentile(tap.latency_us, 0.99), percentile(tap.latency_us, 1.0));
  if (tap.have_status) {
    const auto& s = tap.last;
    std::printf("received=%lld\napplied=%lld\nduplicate=%lld\nout_of_order=%lld\nmalformed=%lld\nunknown_segment=%lld\n"
                "rejected=%lld\nsegments=%d\n",
                static_cast<long long>(s.received), static_cast<long long>(s.applied), static_cast<long long>(s.duplicate),
                static_cast<long long>(s.out_of_order), static_cast<long long>(s.malformed),
                static_cast<long long>(s.unknown_segment), static_cast<long long>(s.rejected), s.segments);
  }
  return 0;
}
