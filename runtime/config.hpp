// runtime.toml: see runtime/README.md. Unknown keys are errors (a typo is never ignored).
#pragma once

#include <stdexcept>
#include <string>

#include "engine.hpp"

namespace ts::runtime {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RuntimeConfig {
  std::string database = "tracksettle.sqlite";
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  std::string load_channel = "TRACK_LOAD";
  std::string prediction_channel = "TRACK_SETTLEMENT";
  std::string maintenance_channel = "TRACK_MAINTENANCE";
  std::string measurement_channel = "TRACK_MEASUREMENT";
  std::string status_channel = "TRACKSETTLE_STATUS";
  // udpm:// input: "direct" reads the datagrams itself (udpm.hpp), "lcm" through LCM's provider.
  std::string receiver = "direct";
  bool audit_log = false;           // table `audit`: every applied increment
  std::int64_t audit_buffer = 65536;  // entries held between commits (a full one commits early)
  std::int64_t calibration_id = 0;  // 0 = newest
  double publish_interval_s = 1.0;
  double commit_interval_s = 1.0;
  double status_interval_s = 1.0;
  double coalesce_us = 0.0;  // direct udpm reader: wait after a small batch (0 = off, max 10,000)
  // [security]: authenticated messages (auth.hpp). require_auth: only signed load counts,
  // maintenance events and measurements are applied. key_file: the keys (mode 0600); with it
  // and require_auth = false, signed messages are verified and unsigned ones still accepted.
  bool require_auth = false;
  std::string key_file;
  Settings model;
};

// Throws ConfigError "FILE: key: problem".
RuntimeConfig load_runtime_config(const std::string& file);

}  // namespace ts::runtime
