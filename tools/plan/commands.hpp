// The subcommands of tracksettle-plan. Each reads the database through a Context and writes
// its answer in the chosen format; errors in user input throw UsageError (exit 2).
#pragma once

#include <cstdint>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>

#include "config.hpp"
#include "forecast.hpp"
#include "line_db.hpp"
#include "table.hpp"

namespace ts::plan {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Context {
  std::string db_path, config_path;
  planning::Format format = planning::Format::Table;
  std::string now_text;  // --now; empty: the newest message time in the database
  runtime::RuntimeConfig config;
  std::unique_ptr<planning::LineDb> db;
  std::int64_t now = 0;
  // Opens the database (--db, else the config's) and fixes `now`; throws UsageError.
  void open();
  std::unique_ptr<planning::Forecaster> forecaster() const;
};

struct DueArgs {
  std::string within = "180d", line, by = "p50";
  double limit_mm = 0.0;
};
struct WhatifArgs {
  double traffic_factor = 1.0, speed_kmh = 0.0, speed_now_kmh = 80.0;
  std::string axle_load, line, by = "p50";
};
struct ScheduleArgs {
  int crews = 0, per_week = 0;
  std::string horizon = "2y", line, by = "p10";
  double possession_m = 1000.0;
};
struct TampedArgs {
  std::string segment, time, kind = "tamping", url, channel;
  std::string key_file, key_id;  // sign the event (runtime/README.md, "Authenticated messages")
};

int band_of(const std::string& by);  // "p10" -> 0 ...
double duration_arg(const std::string& option, const std::string& text);

void run_due(Context& c, const DueArgs& a, std::ostream& out);
void run_segment(Context& c, const std::string& id, std::ostream& out);
void run_whatif(Context& c, const WhatifArgs& a, std::ostream& out);
void run_schedule(Context& c, const ScheduleArgs& a, std::ostream& out);
void run_tamped(Context& c, const TampedArgs& a, std::ostream& out);

}  // namespace ts::plan
