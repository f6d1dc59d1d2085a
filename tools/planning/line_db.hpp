// Read-only view of the runtime's SQLite database (schema in runtime/store.cpp and
// runtime/README.md) for planners: opened as `file:PATH?mode=ro`, so it never writes, never
// creates a missing file and, the database being in WAL mode, never blocks the daemon's commits
// (a reader sees the last committed state while a write transaction is open). All reads through
// one LineDb are one read transaction: one consistent snapshot.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine.hpp"

struct sqlite3;

namespace ts::planning {

struct Stmt;

// A database that is missing, unreadable or not a tracksettle runtime database.
class DbError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalibrationInfo {
  runtime::Calibration cal;
  std::string created_utc, law, params[3], breakage_law, breakage_params, data, code_version, record_json;
};

struct Bin {  // traffic of one axle-load bin, summed over the segment's sources
  double axle_t = 0.0;
  std::int64_t axles = 0;
};

struct PlanSegment {
  std::string id, line;
  double from_m = 0.0, to_m = 0.0, warning_mm = 0.0, limit_mm = 0.0;
  bool has_state = false;  // no row in segment_state yet: no traffic counted
  std::int64_t calibration_id = 0, axles_total = 0, last_utime = 0, last_maintenance_utime = 0;
  // P10, P50, P90 settlement as the daemon publishes it: the runtime's state on the
  // calibration's curves (state_mm) until the segment is measured, then the P50 state scaled
  // by the posterior's theta quantiles (runtime::Engine::band).
  std::array<double, 3> settlement_mm{};
  std::array<double, 3> state_mm{};  // segment_state's settlement columns
  runtime::Posterior posterior;      // measured settlement (schema 4; never measured before)
  std::int64_t last_measurement_utime = 0;
  double equivalent_cycles = 0.0, breakage_cycles = 0.0, rate_cycles_per_s = 0.0, mean_factor = 1.0;
  // Cumulative counts since each source's boot (the traffic mix), summed over sources per load;
  // they live in the LineDb's pool (valid while it lives, until the next segments() call).
  std::span<const Bin> bins;
};

struct Maintenance {
  std::string segment_id, kind;
  std::int64_t utime = 0;
};

struct MeasuredPoint {  // a row of table `measurement` (schema 4)
  std::string segment_id, source_id, kind;
  std::int64_t utime = 0;
  double settlement_mm = 0.0, sigma_mm = 0.0;
  double forecast_mm = 0.0;  // the calibration's P50 (theta = 1) at utime
};

struct Filter {
  std::string line;        // empty: every line
  std::string segment_id;  // empty: every segment
  bool with_bins = true;   // read source_cursor for the traffic mix
};

class LineDb {
 public:
  // Throws DbError naming `path` when it is missing, not SQLite, or lacks the runtime's tables.
  explicit LineDb(const std::string& path);
  ~LineDb();
  LineDb(const LineDb&) = delete;
  LineDb& operator=(const LineDb&) = delete;

  // Ordered by line, chainage, id, with their state and (with_bins) the cursors' traffic mix.
  std::vector<PlanSegment> segments(const Filter& f) const;
  std::map<std::int64_t, CalibrationInfo> calibrations() const;
  std::vector<Maintenance> maintenance(const std::string& segment_id, int limit) const;  // newest first
  // Measured settlement of one segment ("" = all), oldest first; none before schema 4.
  std::vector<MeasuredPoint> measurements(const std::string& segment_id) const;
  // Newest message time over all segments (0 if none): the moment the stored state describes.
  std::int64_t newest_utime() const;
  const std::string& path() const { return path_; }
  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  int version_ = 0;  // PRAGMA user_version
  mutable std::vector<Bin> pool_;
  void add_bins(Stmt& row, std::pair<std::size_t, std::size_t>& span) const;
  void read_bins(const Filter& f, std::vector<PlanSegment>& out) const;
};

}  // namespace ts::planning
