// SQLite persistence for the runtime (WAL, synchronous NORMAL, prepared statements).
// Schema version 2 (PRAGMA user_version; migrations 0 -> 1 -> 2); see runtime/README.md.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "engine.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace ts::runtime {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Store {
 public:
  static constexpr int kSchemaVersion = 2;
  // Opens (creating if missing) and migrates the database.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // The calibration to use: `id`, or the newest when id <= 0. Throws StoreError naming the
  // problem when there is none or it is unusable.
  Calibration load_calibration(std::int64_t id);
  // Segments from the `segments` table with their saved state, and the saved cursors.
  void load(Engine& engine);
  // One transaction: every dirty segment state and cursor, and the audit entries, so state,
  // cursors and audit always agree after a crash. Clears the dirty flags and the audit buffer.
  void commit(Engine& engine);
  void record_maintenance(std::string_view segment, std::string_view kind, std::int64_t utime);
  void checkpoint();  // PRAGMA wal_checkpoint(TRUNCATE)

  // Set-up helpers (tools and tests): insert segments and calibrations.
  void exec(const std::string& sql);
  sqlite3* handle() { return db_; }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* put_state_ = nullptr;
  sqlite3_stmt* put_cursor_ = nullptr;
  sqlite3_stmt* put_maint_ = nullptr;
  sqlite3_stmt* put_audit_ = nullptr;
  std::string path_;
  [[noreturn]] void fail(const std::string& what) const;
};

}  // namespace ts::runtime
