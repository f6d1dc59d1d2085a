// `tamped ID`: publishes maintenance_event_t (msgs/maintenance_event_t.lcm) on the maintenance
// channel, so a running tracksettle-runtime resets that segment. With a database the segment is
// checked to exist first (the runtime would count an unknown one as malformed). With --key-id
// the event goes out signed, in a signed_envelope_t (runtime/auth.hpp).
#include <lcm/lcm-cpp.hpp>

#include "auth.hpp"
#include "commands.hpp"
#include "timefmt.hpp"
#include "tracksettle/maintenance_event_t.hpp"

namespace ts::plan {

void run_tamped(Context& c, const TampedArgs& a, std::ostream& out) {
  if (a.segment.empty() || a.segment.size() > runtime::kMaxIdLength) throw UsageError("ID: expected 1-63 characters");
  if (a.kind != "tamping" && a.kind != "renewal") throw UsageError("--kind: \"" + a.kind + "\": expected tamping or renewal");
  std::int64_t when = planning::now_utime();
  if (!a.time.empty()) {
    const std::string err = planning::parse_time(a.time, when);
    if (!err.empty()) throw UsageError("--time: " + err);
  }
  if (!c.config_path.empty() || !c.db_path.empty()) {
    c.open();
    if (c.db->segments({"", a.segment, false}).empty()) {
      throw UsageError("ID: \"" + a.segment + "\" is not in table `segments` of " + c.db_path);
    }
  }
  const std::string url = a.url.empty() ? c.config.lcm_url : a.url;
  const std::string channel = a.channel.empty() ? c.config.maintenance_channel : a.channel;
  lcm::LCM lc(url);
  if (!lc.good()) throw UsageError("--url: " + url + ": cannot open LCM");
  tracksettle::maintenance_event_t e;
  e.utime = when;
  e.segment_id = a.segment;
  e.kind = a.kind;
  const std::string key_file = a.key_file.empty() && !a.key_id.empty() ? c.config.key_file : a.key_file;
  if (key_file.empty() != a.key_id.empty())
    throw UsageError(a.key_id.empty() ? "--key-id: needed with --key-file (which key signs)"
                                      : "--key-file: needed with --key-id (no security.key_file in the config)");
  int rc = 0;
  if (a.key_id.empty()) {
    rc = lc.publish(channel, &e);
  } else {
    runtime::KeyRing ring;
    try {
      ring = runtime::KeyRing::load(key_file);
    } catch (const runtime::KeyError& err) {
      throw UsageError(std::string("--key-file: ") + err.what());
    }
    std::vector<unsigned char> inner(static_cast<std::size_t>(e.getEncodedSize())), env;
    e.encode(inner.data(), 0, static_cast<int>(inner.size()));
    if (!ring.seal(a.key_id, channel, inner.data(), inner.size(), env))
      throw UsageError("--key-id: \"" + a.key_id + "\" is not in " + key_file);
    rc = lc.publish(channel, env.data(), static_cast<unsigned int>(env.size()));
  }
  if (rc != 0) throw std::runtime_error(url + ": publishing on " + channel + " failed");
  out << "published " << a.kind << " of " << a.segment << " at " << planning::iso_utc(when) << " on " << channel << " ("
      << url << ")" << (a.key_id.empty() ? "" : ", signed with key " + a.key_id) << "\n";
}

}  // namespace ts::plan
