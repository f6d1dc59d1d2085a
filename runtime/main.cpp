// tracksettle-runtime: the embedded settlement daemon. One thread: poll() on the LCM file
// descriptor plus three timers (publish predictions, commit to SQLite, status), a watchdog for
// stale sources, clean shutdown on SIGTERM/SIGINT (flush, checkpoint, exit 0).
//
//   tracksettle-runtime --config runtime.toml [--replay LOGFILE] [--quiet]
//
// Exit codes: 0 clean stop (signal, or end of a replayed log); 2 usage, config or database
// set-up error (message names the input); 1 any other failure.
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <algorithm>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "auth.hpp"
#include "config.hpp"
#include "decode.hpp"
#include "engine.hpp"
#include "store.hpp"
#include "udpm.hpp"
#include "tracksettle/runtime_status_t.hpp"
#include "tracksettle/settlement_prediction_t.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
constexpr std::size_t kCommitRows = 400;
void on_signal(int) { g_stop = 1; }

// Timers run on the monotonic clock; receipt times ("last heard", staleness) on the wall
// clock, because they are stored and must mean the same after a restart or a reboot.
double wall_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

double unix_s() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

std::int64_t unix_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

struct Daemon {
  ts::runtime::RuntimeConfig cfg;
  ts::runtime::Engine& engine;
  ts::runtime::Store& store;
  lcm::LCM& out;
  bool quiet = false;
  tracksettle::settlement_prediction_t pred;
  ts::runtime::LoadCount msg;
  const ts::runtime::KeyRing* keys = nullptr;  // [security] key_file; null: no authentication

  // Receipt times through LCM: its receive time (in a replay, the time the logger received the
  // message, so a replay sees the clock the live daemon saw).
  bool replaying = false;
  double last_recv_s = 0.0;
  double now_s() const { return replaying ? last_recv_s : unix_s(); }
  void on_load(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    last_recv_s = 1e-6 * static_cast<double>(rbuf->recv_utime);
    load(channel, rbuf->data, rbuf->data_size, last_recv_s);
  }
  void on_maintenance(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    last_recv_s = 1e-6 * static_cast<double>(rbuf->recv_utime);
    maintenance(channel, rbuf->data, rbuf->data_size, last_recv_s);
  }
  void on_measurement(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    last_recv_s = 1e-6 * static_cast<double>(rbuf->recv_utime);
    measurement(channel, rbuf->data, rbuf->data_size, last_recv_s);
  }
  // The direct udpm reader: one datagram's channel and payload (other channels are ignored,
  // as LCM does for channels nobody subscribed to).
  void on_datagram(std::string_view channel, const void* data, std::size_t size, double now) {
    if (channel == cfg.load_channel) load(channel, data, size, now);
    else if (channel == cfg.maintenance_channel) maintenance(channel, data, size, now);
    else if (channel == cfg.measurement_channel) measurement(channel, data, size, now);
  }
  // With a key file: an envelope is opened (its payload handed on, `signer` its key id); an
  // unsigned message passes only without require_auth (signer empty). False: refused and
  // counted by reason (runtime/README.md, "Authenticated messages").
  bool authentic(std::string_view channel, const void*& data, std::size_t& size, std::string_view& signer) {
    signer = {};
    if (!keys) return true;
    const unsigned char* payload = nullptr;
    std::size_t n = 0;
    const ts::runtime::AuthResult r = keys->open(channel, data, size, payload, n, signer);
    if (r == ts::runtime::AuthResult::Unsigned && !cfg.require_auth) return true;
    if (r != ts::runtime::AuthResult::Ok) {
      engine.count_unauthenticated(r);
      return false;
    }
    data = payload;
    size = n;
    return true;
  }
  // A signed count or measurement speaks for its source only: the key must be the source's.
  bool signed_by_source(std::string_view signer, std::string_view source_id) {
    if (signer.empty() || signer == source_id) return true;
    engine.count_unauthenticated(ts::runtime::AuthResult::WrongSource);
    return false;
  }
  void load(std::string_view channel, const void* data, std::size_t size, double now) {
    std::string_view signer;
    if (!authentic(channel, data, size, signer)) return;
    if (!ts::runtime::decode_load_count(data, size, msg)) {
      engine.count_malformed();
    } else if (signed_by_source(signer, msg.source_id)) {
      engine.apply(msg, now);
    }
  }
  void maintenance(std::string_view channel, const void* data, std::size_t size, double now) {
    std::string_view signer;
    if (!authentic(channel, data, size, signer)) return;
    ts::runtime::MaintenanceEvent e;
    if (!ts::runtime::decode_maintenance(data, size, e)) {
      engine.count_malformed_maintenance();
      return;
    }
    // Not cumulative like the counts, so it is made durable at once: the event and the state it
    // reset go into one transaction (after the one in flight, which holds the older state).
    if (engine.maintenance(e.segment_id, e.kind, e.utime, now) == ts::runtime::Outcome::Applied) store.commit(engine);
  }
  void measurement(std::string_view channel, const void* data, std::size_t size, double now) {
    std::string_view signer;
    if (!authentic(channel, data, size, signer)) return;
    ts::runtime::Measurement m;
    if (!ts::runtime::decode_measurement(data, size, m)) {
      engine.count_malformed_measurement();
      return;
    }
    if (!signed_by_source(signer, m.source_id)) return;
    // Not cumulative either: durable at once, with the posterior it produced.
    if (engine.measure(m, now) == ts::runtime::Outcome::Applied) store.commit(engine);
  }
  void publish_predictions() {
    const double now = now_s();
    for (const std::uint32_t i : engine.changed()) {
      ts::runtime::Segment& s = engine.segments()[i];
      const ts::runtime::Prediction p = engine.predict(s, now);
      pred.utime = p.utime;
      pred.segment_id.assign(s.id);
      pred.calibration_id = engine.calibration().id;
      pred.axles_total = s.axles_total;
      pred.equivalent_cycles = engine.equivalent_cycles(s);
      pred.settlement_mm = p.settlement_mm;
      pred.settlement_p10_mm = p.p10_mm;
      pred.settlement_p90_mm = p.p90_mm;
      pred.breakage = p.breakage;
      pred.limit_mm = s.limit_mm;
      pred.limit_p10_utime = p.limit_p10_utime;
      pred.limit_p50_utime = p.limit_p50_utime;
      pred.limit_p90_utime = p.limit_p90_utime;
      pred.status = static_cast<std::int8_t>(p.status);
      out.publish(cfg.prediction_channel, &pred);
      s.publish = false;
    }
    engine.changed().clear();
  }
  void publish_status() {
    const ts::runtime::Counters& c = engine.counters();
    tracksettle::runtime_status_t st;
    st.utime = unix_us();
    st.received = c.received;
    st.applied = c.applied;
    st.duplicate = c.duplicate;
    st.out_of_order = c.out_of_order;
    st.malformed = c.malformed;
    st.unknown_segment = c.unknown_segment;
    st.rejected = c.rejected;
    st.segments = static_cast<std::int32_t>(engine.segments().size());
    st.stale_sources = engine.stale_sources(now_s());
    out.publish(cfg.status_channel, &st);
  }
  // Last predictions and status, state durable and the WAL folded back into the database.
  void finish(const char* why) {
    publish_predictions();
    store.commit(engine);
    publish_status();
    store.checkpoint();
    report(why);
  }
  static void print_counters(const char* what, const ts::runtime::Counters& c) {
    std::fprintf(stderr,
                 "tracksettle-runtime: %s: received %lld, applied %lld, duplicate %lld, out of order %lld, "
                 "malformed %lld, unknown segment %lld, rejected %lld\n",
                 what, static_cast<long long>(c.received), static_cast<long long>(c.applied),
                 static_cast<long long>(c.duplicate), static_cast<long long>(c.out_of_order),
                 static_cast<long long>(c.malformed), static_cast<long long>(c.unknown_segment),
                 static_cast<long long>(c.rejected));
  }
  void report(const char* why) const {
    if (quiet) return;
    print_counters(why, engine.counters());
    print_counters("of which maintenance events", engine.maintenance_counters());
    print_counters("of which measurements", engine.measurement_counters());
    if (keys) {
      const ts::runtime::AuthCounters& a = engine.auth_counters();
      std::fprintf(stderr,
                   "tracksettle-runtime: refused by authentication (counted as rejected): unsigned %lld, unknown key "
                   "%lld, bad tag %lld, wrong channel %lld, wrong source %lld\n",
                   static_cast<long long>(a.unsigned_messages), static_cast<long long>(a.unknown_key),
                   static_cast<long long>(a.bad_tag), static_cast<long long>(a.wrong_channel),
                   static_cast<long long>(a.wrong_source));
    }
    if (engine.audit_overflow() > 0)
      std::fprintf(stderr, "tracksettle-runtime: %lld audit entries did not fit the buffer (raise audit_buffer)\n",
                   static_cast<long long>(engine.audit_overflow()));
  }
};

int usage(const char* why) {
  if (why) std::fprintf(stderr, "error: %s\n", why);
  std::fprintf(why ? stderr : stdout,
               "usage: tracksettle-runtime --config runtime.toml [--replay LOGFILE] [--init] [--quiet]\n"
               "  Subscribes to load counts over LCM, predicts settlement per segment with the\n"
               "  calibrated laws, persists state in SQLite, publishes predictions and status.\n"
               "  --replay LOGFILE  run over an lcm-logger log as fast as possible, then exit\n"
               "  --init            create or migrate the database, then exit\n");
  return why ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_file, replay_file;
  bool quiet = false, init = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(nullptr);
    if (a == "--quiet") {
      quiet = true;
    } else if (a == "--init") {
      init = true;
    } else if ((a == "--config" || a == "--replay") && i + 1 < argc) {
      (a == "--config" ? config_file : replay_file) = argv[++i];
    } else {
      return usage(("unknown or incomplete argument \"" + a + "\"").c_str());
    }
  }
  if (config_file.empty()) return usage("--config is required");
  try {
    ts::runtime::RuntimeConfig cfg = ts::runtime::load_runtime_config(config_file);
    std::unique_ptr<ts::runtime::Store> store;
    ts::runtime::Calibration cal;
    try {
      store = std::make_unique<ts::runtime::Store>(cfg.database);
      if (init) {
        std::printf("tracksettle-runtime: %s: schema version %d ready (fill `segments` and `calibration`)\n",
                    cfg.database.c_str(), ts::runtime::Store::kSchemaVersion);
        return 0;
      }
      cal = store->load_calibration(cfg.calibration_id);
    } catch (const ts::runtime::StoreError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
    ts::runtime::KeyRing ring;
    if (!cfg.key_file.empty()) {
      try {
        ring = ts::runtime::KeyRing::load(cfg.key_file);
      } catch (const ts::runtime::KeyError& e) {
        std::fprintf(stderr, "error: %s: security.key_file: %s\n", config_file.c_str(), e.what());
        return 2;
      }
    }
    ts::runtime::Engine engine(cal, cfg.model);
    store->load(engine);
    if (engine.segments().empty()) {
      std::fprintf(stderr, "error: %s: table `segments` is empty; add the track segments and their limits first\n",
                   cfg.database.c_str());
      return 2;
    }
    if (cfg.audit_log) engine.enable_audit(static_cast<std::size_t>(cfg.audit_buffer));
    engine.set_commit_hook(store.get());
    malloc_trim(0);  // give back what loading the state used (it is not needed again)
    lcm::LCM out(cfg.lcm_url);
    if (!out.good()) {
      std::fprintf(stderr, "error: %s: lcm_url \"%s\": cannot open LCM\n", config_file.c_str(), cfg.lcm_url.c_str());
      return 2;
    }
    std::unique_ptr<lcm::LCM> replay_in;
    if (!replay_file.empty()) {
      replay_in = std::make_unique<lcm::LCM>("file://" + replay_file + "?speed=0&mode=r");
      if (!replay_in->good()) {
        std::fprintf(stderr, "error: --replay %s: cannot open the log\n", replay_file.c_str());
        return 2;
      }
    }
    lcm::LCM& in = replay_in ? *replay_in : out;
    Daemon d{cfg, engine, *store, out, quiet, {}, {}, cfg.key_file.empty() ? nullptr : &ring};
    d.replaying = replay_in != nullptr;
    // Live udpm input is read directly unless configured otherwise; everything else (replay,
    // memq, tcpq, ...) through LCM.
    std::unique_ptr<ts::runtime::UdpmReceiver> direct;
    ts::runtime::UdpmAddress ua;
    std::string why;
    if (!replay_in && cfg.receiver == "direct" && ts::runtime::parse_udpm_url(cfg.lcm_url, ua, why)) {
      try {
        direct = std::make_unique<ts::runtime::UdpmReceiver>(ua);
      } catch (const std::runtime_error& e) {
        std::fprintf(stderr, "error: %s: lcm_url: %s\n", config_file.c_str(), e.what());
        return 2;
      }
    } else if (!replay_in && cfg.receiver == "direct" && cfg.lcm_url.rfind("udpm://", 0) == 0) {
      std::fprintf(stderr, "error: %s: lcm_url \"%s\": %s\n", config_file.c_str(), cfg.lcm_url.c_str(), why.c_str());
      return 2;
    } else {
      lcm::Subscription* sub = in.subscribe(cfg.load_channel, &Daemon::on_load, &d);
      sub->setQueueCapacity(100000);
      in.subscribe(cfg.maintenance_channel, &Daemon::on_maintenance, &d)->setQueueCapacity(1000);
      in.subscribe(cfg.measurement_channel, &Daemon::on_measurement, &d)->setQueueCapacity(100000);
    }
    if (!quiet) {
      std::fprintf(stderr, "tracksettle-runtime: %zu segments, calibration %lld (%s), %s %s\n",
                   engine.segments().size(), static_cast<long long>(cal.id),
                   ts::laws::info(cal.settlement[1].family).name, replay_in ? "replaying" : "listening on",
                   replay_in ? replay_file.c_str() : cfg.lcm_url.c_str());
      if (direct)
        std::fprintf(stderr, "tracksettle-runtime: direct udpm receiver, socket buffer %d bytes\n", direct->socket_buffer_bytes());
      if (d.keys)
        std::fprintf(stderr, "tracksettle-runtime: %zu keys from %s; %s\n", ring.size(), cfg.key_file.c_str(),
                     cfg.require_auth ? "only signed messages are applied" : "signed messages verified, unsigned accepted");
    }
    if (replay_in) {
      while (in.handle() == 0) {
        if (engine.audit_nearly_full()) store->commit(engine);
      }
      d.finish("replay done");
      return 0;
    }
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    double next_pub = wall_s() + cfg.publish_interval_s, next_commit = wall_s() + cfg.commit_interval_s,
           next_status = wall_s() + cfg.status_interval_s;
    // publish_interval_s = 0: predictions go out as soon as a drained batch has been applied.
    const bool immediate = cfg.publish_interval_s == 0.0;
    pollfd pfd{direct ? direct->fd() : in.getFileno(), POLLIN, 0};
    while (!g_stop) {
      const double now = wall_s();
      const double next = immediate ? std::min(next_commit, next_status) : std::min({next_pub, next_commit, next_status});
      // While a commit is in flight the loop does not sleep: it alternates reception and rows.
      const int timeout_ms = store->commit_in_flight() ? 0 : std::max(0, static_cast<int>(std::ceil((next - now) * 1e3)));
      const int rc = poll(&pfd, 1, timeout_ms);
      if (rc > 0 && (pfd.revents & POLLIN)) {
        if (direct) {
          const double t_rx = unix_s();
          const int got = direct->drain([&](std::string_view ch, const void* p, std::size_t n) { d.on_datagram(ch, p, n, t_rx); },
                                        [&] { engine.count_malformed(); }, 64);
          // Coalescing: after a small batch, let datagrams gather for coalesce_us before the
          // next poll, so each system call carries more of them (CPU per message against
          // latency; 0 = off).
          if (cfg.coalesce_us > 0.0 && got < ts::runtime::UdpmReceiver::kBatch) {
            const timespec ts{0, static_cast<long>(cfg.coalesce_us * 1e3)};
            nanosleep(&ts, nullptr);
          }
        } else {
          for (int k = 0; k < 4096; ++k) {
            if (in.handleTimeout(0) <= 0) break;
          }
        }
      }
      const double t = wall_s();
      if (engine.audit_nearly_full()) store->commit(engine);  // the audit buffer is never overrun
      if (immediate ? !engine.changed().empty() : t >= next_pub) {
        d.publish_predictions();
        next_pub = t + cfg.publish_interval_s;
      }
      // The commit is spread over the loop, kCommitRows rows (~1 ms) between receptions, so a
      // 10,000-segment commit does not hold back messages for tens of milliseconds.
      if (store->commit_in_flight()) {
        store->continue_commit(engine, kCommitRows);
      } else if (t >= next_commit) {
        store->begin_commit(engine);
        store->continue_commit(engine, kCommitRows);
        next_commit = t + cfg.commit_interval_s;
      }
      if (t >= next_status) {
        // Staleness changes are published as predictions (status 3 on, and off again).
        engine.update_stale(d.now_s());
        d.publish_status();
        next_status = t + cfg.status_interval_s;
      }
    }
    d.finish("stopped");
    return 0;
  } catch (const ts::runtime::ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
