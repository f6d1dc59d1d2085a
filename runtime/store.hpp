// SQLite persistence for the runtime (WAL, synchronous NORMAL, prepared statements).
// Schema version 4 (PRAGMA user_version; migrations 0 -> 1 -> 2 -> 3 -> 4); see runtime/README.md.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace ts::runtime {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Store : public CommitHook {
 public:
  static constexpr int kSchemaVersion = 4;
  // Opens (creating if missing) and migrates the database.
  explicit Store(const std::string& path);
  ~Store() override;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // The calibration to use: `id`, or the newest when id <= 0. Throws StoreError naming the
  // problem when there is none or it is unusable.
  Calibration load_calibration(std::int64_t id);
  // Segments from the `segments` table with their saved state, and the saved cursors.
  void load(Engine& engine);
  // One transaction: every dirty segment state and cursor, the audit entries and the applied
  // maintenance events, so state, cursors, audit and maintenance log always agree after a crash. Clears the dirty flags and the audit buffer.
  // Finishes a commit in flight first.
  void commit(Engine& engine);
  // The same transaction spread over the daemon's loop so a large commit never stalls
  // reception: begin_commit() opens it and takes the dirty rows as of now (marking them
  // pending); continue_commit() writes up to max_rows of them and, when all are written, the
  // audit entries of that moment and COMMIT (returns true then). Messages applied meanwhile
  // first have their pending rows written unchanged (before_change, via Engine's hook), so the
  // transaction holds exactly the state when it began; what they change goes in the next one.
  void begin_commit(Engine& engine);
  bool continue_commit(Engine& engine, std::size_t max_rows);
  bool commit_in_flight() const { return in_flight_; }
  void before_change(Segment& s, Cursor* c) override;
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
  sqlite3_stmt* put_meas_ = nullptr;
  Engine* engine_ = nullptr;             // of the commit in flight
  bool in_flight_ = false;
  std::vector<std::uint32_t> todo_seg_, todo_cur_;
  std::size_t seg_pos_ = 0, cur_pos_ = 0, audit_count_ = 0, maint_count_ = 0, meas_count_ = 0;
  void write_segment(const Engine& e, const Segment& s);
  void write_cursor(const Engine& e, const Cursor& c);
  // One row of the open commit; on failure rolls it back and throws StoreError naming `what`.
  void step_in_commit(sqlite3_stmt* st, const char* what);
  std::string path_;
  void open();   // the constructor's work
  void close();  // finalizes the statements and closes the handle (also when open() threw)
  [[noreturn]] void fail(const std::string& what) const;
};

}  // namespace ts::runtime
