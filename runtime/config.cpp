#include "config.hpp"

#include <cmath>
#include <set>

#include <toml++/toml.h>

namespace ts::runtime {
namespace {

struct View {
  const toml::table* t;
  std::string path, file;
  std::set<std::string> used;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file + ": " + (path.empty() ? "" : path + ".") + key + ": " + what);
  }
  void str(const char* key, std::string& out) {
    used.insert(key);
    if (const toml::node* n = t->get(key)) {
      auto v = n->value<std::string>();
      if (!v || v->empty()) fail(key, "expected a non-empty string");
      out = *v;
    }
  }
  void num(const char* key, double& out, double lo, double hi) {
    used.insert(key);
    if (const toml::node* n = t->get(key)) {
      auto v = n->value<double>();
      if (!v || !std::isfinite(*v)) fail(key, "expected a number");
      if (!(*v >= lo && *v <= hi)) fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      out = *v;
    }
  }
  void flag(const char* key, bool& out) {
    used.insert(key);
    if (const toml::node* n = t->get(key)) {
      auto v = n->value<bool>();
      if (!v) fail(key, "expected true or false");
      out = *v;
    }
  }
  void finish() const {
    for (const auto& [k, v] : *t) {
      if (!used.count(std::string(k.str())) && !v.is_table()) fail(std::string(k.str()), "unknown key");
    }
  }
};

}  // namespace

RuntimeConfig load_runtime_config(const std::string& file) {
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw ConfigError(file + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  RuntimeConfig c;
  View r{&root, "", file, {}};
  r.str("database", c.database);
  r.str("lcm_url", c.lcm_url);
  r.str("receiver", c.receiver);
  r.flag("audit_log", c.audit_log);
  double ab = static_cast<double>(c.audit_buffer);
  r.num("audit_buffer", ab, 8192.0, 1e8);
  c.audit_buffer = static_cast<std::int64_t>(ab);
  if (c.receiver != "direct" && c.receiver != "lcm") r.fail("receiver", "expected \"direct\" or \"lcm\"");
  double cal = 0.0;
  r.num("calibration_id", cal, 0.0, 9e15);
  c.calibration_id = static_cast<std::int64_t>(cal);
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (!v.is_table()) continue;
    View t{v.as_table(), key, file, {}};
    if (key == "channels") {
      t.str("load", c.load_channel);
      t.str("prediction", c.prediction_channel);
      t.str("maintenance", c.maintenance_channel);
      t.str("measurement", c.measurement_channel);
      t.str("status", c.status_channel);
    } else if (key == "model") {
      t.num("cycles_per_axle", c.model.cycles_per_axle, 1e-6, 1e3);
      t.num("cycle_length_m", c.model.cycle_length_m, 0.1, 100.0);
      t.num("reference_axle_t", c.model.reference_axle_t, 1e-3, 200.0);
      t.num("reference_stress_pa", c.model.reference_stress_pa, 1.0, 1e8);
      t.num("max_axle_t", c.model.max_axle_t, 1e-3, 1e3);
      double years = c.model.horizon_s / (365.25 * 86400.0);
      t.num("horizon_years", years, 0.01, 1000.0);
      c.model.horizon_s = years * 365.25 * 86400.0;
      double rate_days = c.model.rate_time_constant_s / 86400.0;
      t.num("rate_time_constant_days", rate_days, 1e-6, 3650.0);
      c.model.rate_time_constant_s = rate_days * 86400.0;
      double maxax = static_cast<double>(c.model.max_axles_per_message);
      t.num("max_axles_per_message", maxax, 1.0, 1e12);
      c.model.max_axles_per_message = static_cast<std::int64_t>(maxax);
    } else if (key == "security") {
      t.flag("require_auth", c.require_auth);
      t.str("key_file", c.key_file);
    } else if (key == "timing") {
      t.num("publish_interval_s", c.publish_interval_s, 0.0, 3600.0);  // 0 = as soon as applied
      t.num("commit_interval_s", c.commit_interval_s, 1e-3, 3600.0);
      t.num("status_interval_s", c.status_interval_s, 1e-3, 3600.0);
      t.num("coalesce_us", c.coalesce_us, 0.0, 10000.0);
      t.num("stale_after_s", c.model.stale_after_s, 1.0, 1e9);
    } else {
      r.fail(key, "unknown table");
    }
    t.finish();
  }
  r.finish();
  if (c.require_auth && c.key_file.empty()) r.fail("security.require_auth", "true needs security.key_file (the keys)");
  return c;
}

}  // namespace ts::runtime
