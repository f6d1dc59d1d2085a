#include "commands.hpp"

#include "timefmt.hpp"

namespace ts::plan {

void Context::open() {
  if (!config_path.empty()) {
    try {
      config = runtime::load_runtime_config(config_path);
    } catch (const runtime::ConfigError& e) {
      throw UsageError(std::string("--config: ") + e.what());
    }
    if (db_path.empty()) db_path = config.database;
  }
  if (db_path.empty()) throw UsageError("--db: no database given (use --db FILE or --config runtime.toml)");
  try {
    db = std::make_unique<planning::LineDb>(db_path);
  } catch (const planning::DbError& e) {
    throw UsageError(std::string("--db: ") + e.what());
  }
  if (!now_text.empty()) {
    const std::string err = planning::parse_time(now_text, now);
    if (!err.empty()) throw UsageError("--now: " + err);
  } else {
    now = db->newest_utime();
    if (now <= 0) now = planning::now_utime();
  }
}

std::unique_ptr<planning::Forecaster> Context::forecaster() const {
  std::map<std::int64_t, planning::CalibrationInfo> cals;
  try {
    cals = db->calibrations();
  } catch (const planning::DbError& e) {
    throw UsageError(std::string("--db: ") + e.what());
  }
  if (cals.empty()) {
    throw UsageError("--db: " + db_path + ": no calibration in table `calibration` (store one with `tracksettle-offline fit --store`)");
  }
  return std::make_unique<planning::Forecaster>(cals, config.model);
}

int band_of(const std::string& by) { return by == "p10" ? 0 : by == "p50" ? 1 : 2; }

double duration_arg(const std::string& option, const std::string& text) {
  double s = 0.0;
  const std::string err = planning::parse_duration(text, s);
  if (!err.empty()) throw UsageError(option + ": " + err);
  return s;
}

}  // namespace ts::plan
