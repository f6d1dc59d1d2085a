// Shared by the runtime's tests: a log-law calibration, an engine with two segments, load
// counts as publishers send them, and fresh databases.
#pragma once

#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <sqlite3.h>
#include <unistd.h>

#include "decode.hpp"
#include "engine.hpp"
#include "store.hpp"
#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"

namespace ts::runtime::test {

inline Calibration log_calibration(double exponent = 1.0) {
  Calibration c;
  c.id = 7;
  c.settlement[0] = {ts::laws::Family::Log, {1.5, 1.2, 0.0}};
  c.settlement[1] = {ts::laws::Family::Log, {2.0, 1.5, 0.0}};
  c.settlement[2] = {ts::laws::Family::Log, {2.5, 1.8, 0.0}};
  c.has_breakage = true;
  c.breakage = {ts::laws::Family::BreakageHyperbolic, {0.1, 1e4, 0.0}};
  c.load_exponent = exponent;
  return c;
}

inline Engine make_engine(double exponent = 1.0) {
  Engine e(log_calibration(exponent), Settings{});
  Segment s;
  s.id = "seg-0";
  s.warning_mm = 20.0;
  s.limit_mm = 30.0;
  e.add_segment(s);
  s.id = "seg-1";
  e.add_segment(s);
  return e;
}

inline tracksettle::load_count_t message(const char* seg, std::int64_t seq, std::vector<std::int64_t> counts,
                                  std::int64_t boot = 1, std::vector<float> loads = {20.0f, 30.0f, 36.0f}) {
  tracksettle::load_count_t m;
  m.utime = 1767225600000000LL + seq * 3600000000LL;
  m.source_id = "src-a";
  m.boot_id = boot;
  m.seq = seq;
  m.segment_id = seg;
  m.n_bins = static_cast<std::int32_t>(loads.size());
  m.axle_load_t = loads;
  m.axles_cumulative = counts;
  m.speed_kmh = 80.0f;
  return m;
}

inline std::vector<unsigned char> encode(const tracksettle::load_count_t& m) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

// A fresh path for a test database: in a directory of this process (two test runs at once,
// e.g. the Release and the sanitizer build, never share a file), without the -wal and -shm
// files a killed run may have left.
struct TestDir {  // removed when the test process exits
  std::filesystem::path path;
  TestDir() : path(std::filesystem::temp_directory_path() / ("tracksettle-test-" + std::to_string(getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~TestDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};
inline std::string test_db_path(const std::string& name) {
  static TestDir dir;
  const std::string db = (dir.path / name).string();
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(db + suffix);
  return db;
}

// A new runtime database in the temporary directory: a log-law calibration (id 1, exponent 1)
// and segments seg-0 .. seg-(n-1) with 20/30 mm limits.
inline std::string fresh_db(const char* name, int n_segments) {
  const std::string db = test_db_path(name);
  Store st(db);
  st.exec("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
          "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 1.0)");
  for (int k = 0; k < n_segments; ++k)
    st.exec("INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-" + std::to_string(k) + "', 'L', 20, 30)");
  return db;
}

inline Outcome feed(Engine& e, const tracksettle::load_count_t& m) {
  const auto buf = encode(m);
  LoadCount lc;
  REQUIRE(decode_load_count(buf.data(), buf.size(), lc));
  return e.apply(lc, 0.0);
}

// A database as the first release (schema version 1) wrote it: its tables, verbatim, and
// user_version 1; `extra_sql` fills it. Opening it with Store migrates it.
inline void v1_database(const std::string& db, const std::string& extra_sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  const std::string sql = R"sql(
CREATE TABLE calibration(calibration_id INTEGER PRIMARY KEY, created_utc TEXT NOT NULL, law TEXT NOT NULL,
  params_p10 TEXT NOT NULL, params_p50 TEXT NOT NULL, params_p90 TEXT NOT NULL,
  load_exponent REAL NOT NULL DEFAULT 1.0, breakage_law TEXT, breakage_params TEXT, data TEXT,
  code_version TEXT, record_json TEXT);
CREATE TABLE segments(segment_id TEXT PRIMARY KEY, line TEXT NOT NULL DEFAULT '',
  chainage_from_m REAL NOT NULL DEFAULT 0, chainage_to_m REAL NOT NULL DEFAULT 0,
  warning_mm REAL NOT NULL, limit_mm REAL NOT NULL);
CREATE TABLE segment_state(segment_id TEXT PRIMARY KEY, calibration_id INTEGER NOT NULL,
  axles_total INTEGER NOT NULL, equivalent_cycles REAL NOT NULL, settlement_p10_mm REAL NOT NULL,
  settlement_mm REAL NOT NULL, settlement_p90_mm REAL NOT NULL, breakage_cycles REAL NOT NULL,
  rate_cycles_per_s REAL NOT NULL, mean_factor REAL NOT NULL, factor_weight REAL NOT NULL,
  last_utime INTEGER NOT NULL, pending_cycles REAL NOT NULL, last_maintenance_utime INTEGER NOT NULL) WITHOUT ROWID;
CREATE TABLE source_cursor(source_id TEXT NOT NULL, segment_id TEXT NOT NULL, boot_id INTEGER NOT NULL,
  seq INTEGER NOT NULL, n_bins INTEGER NOT NULL, axle_load_t BLOB NOT NULL, axles BLOB NOT NULL,
  PRIMARY KEY(source_id, segment_id)) WITHOUT ROWID;
CREATE TABLE maintenance(segment_id TEXT NOT NULL, utime INTEGER NOT NULL, kind TEXT NOT NULL);
PRAGMA user_version=1;
)sql" + extra_sql;
  char* err = nullptr;
  const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  if (rc != SQLITE_OK) throw std::runtime_error(db + ": building the version-1 database: " + msg);
}

// The same, received at wall-clock time now_s (staleness).
inline Outcome feed_at(Engine& e, const tracksettle::load_count_t& m, double now_s) {
  const auto buf = encode(m);
  LoadCount lc;
  REQUIRE(decode_load_count(buf.data(), buf.size(), lc));
  return e.apply(lc, now_s);
}

}  // namespace ts::runtime::test
