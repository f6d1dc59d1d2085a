#include "store.hpp"

#include "calibration_factors.hpp"

#include <sqlite3.h>

#include <array>
#include <cstring>

namespace ts::runtime {
namespace {

const char* kSchemaV1 = R"sql(
CREATE TABLE IF NOT EXISTS calibration(
  calibration_id INTEGER PRIMARY KEY,
  created_utc TEXT NOT NULL,
  law TEXT NOT NULL,
  params_p10 TEXT NOT NULL,
  params_p50 TEXT NOT NULL,
  params_p90 TEXT NOT NULL,
  load_exponent REAL NOT NULL DEFAULT 1.0,
  breakage_law TEXT,
  breakage_params TEXT,
  data TEXT,
  code_version TEXT,
  record_json TEXT);
CREATE TABLE IF NOT EXISTS segments(
  segment_id TEXT PRIMARY KEY,
  line TEXT NOT NULL DEFAULT '',
  chainage_from_m REAL NOT NULL DEFAULT 0,
  chainage_to_m REAL NOT NULL DEFAULT 0,
  warning_mm REAL NOT NULL,
  limit_mm REAL NOT NULL);
CREATE TABLE IF NOT EXISTS segment_state(
  segment_id TEXT PRIMARY KEY,
  calibration_id INTEGER NOT NULL,
  axles_total INTEGER NOT NULL,
  equivalent_cycles REAL NOT NULL,   -- derived (s50(N) = S50), for readers such as planners
  settlement_p10_mm REAL NOT NULL,
  settlement_mm REAL NOT NULL,
  settlement_p90_mm REAL NOT NULL,
  breakage_cycles REAL NOT NULL,
  rate_cycles_per_s REAL NOT NULL,
  mean_factor REAL NOT NULL,
  factor_weight REAL NOT NULL,
  last_utime INTEGER NOT NULL,
  pending_cycles REAL NOT NULL,
  last_maintenance_utime INTEGER NOT NULL) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS source_cursor(
  source_id TEXT NOT NULL,
  segment_id TEXT NOT NULL,
  boot_id INTEGER NOT NULL,
  seq INTEGER NOT NULL,
  n_bins INTEGER NOT NULL,
  axle_load_t BLOB NOT NULL,
  axles BLOB NOT NULL,
  PRIMARY KEY(source_id, segment_id)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS maintenance(
  segment_id TEXT NOT NULL,
  utime INTEGER NOT NULL,
  kind TEXT NOT NULL);
)sql";

// Version 2: the optional audit log of applied increments (written in the commit transaction
// with the state and cursors it produced).
const char* kSchemaV2 = R"sql(
CREATE TABLE IF NOT EXISTS audit(
  utime INTEGER NOT NULL,
  source_id TEXT NOT NULL,
  segment_id TEXT NOT NULL,
  boot_id INTEGER NOT NULL,
  seq INTEGER NOT NULL,
  axles INTEGER NOT NULL,
  cycles REAL NOT NULL,
  settlement_mm REAL NOT NULL);
CREATE INDEX IF NOT EXISTS audit_segment ON audit(segment_id, utime);
)sql";

// Version 3: the identity of a segment's last maintenance event (its kind; the utime was
// already stored) and "last heard" (wall clock, Unix seconds) per segment and cursor, so
// duplicates and staleness are recognised across restarts. The kind of existing rows comes
// from the maintenance log (renewal where both kinds share the utime).
const char* kSchemaV3 = R"sql(
ALTER TABLE segment_state ADD COLUMN last_maintenance_kind INTEGER NOT NULL DEFAULT 0;
ALTER TABLE segment_state ADD COLUMN last_heard_unix_s REAL NOT NULL DEFAULT -1;
ALTER TABLE source_cursor ADD COLUMN last_heard_unix_s REAL NOT NULL DEFAULT -1;
UPDATE segment_state SET last_maintenance_kind = COALESCE((
  SELECT MAX(CASE m.kind WHEN 'renewal' THEN 2 WHEN 'tamping' THEN 1 ELSE 0 END) FROM maintenance m
  WHERE m.segment_id = segment_state.segment_id AND m.utime = segment_state.last_maintenance_utime), 0);
)sql";

// Version 4: measured settlement (runtime/README.md, "Measured settlement"). Per segment the
// posterior's sums and its quantiles (derived, for readers), the identity of the last applied
// measurement; every applied measurement in `measurement`, with the forecast it was compared
// with. Existing rows: never measured (the prior).
const char* kSchemaV4 = R"sql(
ALTER TABLE segment_state ADD COLUMN measurements INTEGER NOT NULL DEFAULT 0;
ALTER TABLE segment_state ADD COLUMN measurement_info_a REAL NOT NULL DEFAULT 0;
ALTER TABLE segment_state ADD COLUMN measurement_info_b REAL NOT NULL DEFAULT 0;
ALTER TABLE segment_state ADD COLUMN theta_p10 REAL NOT NULL DEFAULT 1;
ALTER TABLE segment_state ADD COLUMN theta_p50 REAL NOT NULL DEFAULT 1;
ALTER TABLE segment_state ADD COLUMN theta_p90 REAL NOT NULL DEFAULT 1;
ALTER TABLE segment_state ADD COLUMN last_measurement_utime INTEGER NOT NULL DEFAULT 0;
CREATE TABLE IF NOT EXISTS measurement(
  segment_id TEXT NOT NULL,
  utime INTEGER NOT NULL,
  source_id TEXT NOT NULL,
  kind TEXT NOT NULL,
  settlement_mm REAL NOT NULL,
  sigma_mm REAL NOT NULL,
  forecast_mm REAL NOT NULL);
CREATE INDEX IF NOT EXISTS measurement_segment ON measurement(segment_id, utime);
)sql";

}  // namespace

void Store::fail(const std::string& what) const {
  throw StoreError(path_ + ": " + what + ": " + (db_ ? sqlite3_errmsg(db_) : "cannot open"));
}

Store::Store(const std::string& path) : path_(path) {
  // A constructor that throws runs no destructor: close what was opened before rethrowing.
  try {
    open();
  } catch (...) {
    close();
    throw;
  }
}

void Store::close() {
  for (sqlite3_stmt** st : {&put_state_, &put_cursor_, &put_maint_, &put_audit_, &put_meas_}) {
    sqlite3_finalize(*st);
    *st = nullptr;
  }
  sqlite3_close(db_);
  db_ = nullptr;
}

void Store::open() {
  const std::string& path = path_;
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    fail("cannot open database");
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  // A small page cache (1 MiB instead of 2): the daemon writes rows, it does not query; keeps the
  // resident set of a 10,000-segment line small on a wayside computer.
  exec("PRAGMA cache_size=-1024");
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "PRAGMA user_version", -1, &st, nullptr) != SQLITE_OK) fail("reading user_version");
  int version = 0;
  if (sqlite3_step(st) == SQLITE_ROW) version = sqlite3_column_int(st, 0);
  sqlite3_finalize(st);
  if (version > kSchemaVersion) {
    throw StoreError(path + ": schema version " + std::to_string(version) + " is newer than this runtime (" +
                     std::to_string(kSchemaVersion) + "); upgrade tracksettle-runtime");
  }
  // Migrations by user_version, each in its own transaction: 0 -> 1 creates the tables, 1 -> 2
  // adds the audit log, 2 -> 3 the maintenance kind and last-heard columns, 3 -> 4 measured
  // settlement. Stored rows are kept.
  const std::array<const char*, kSchemaVersion> steps = {kSchemaV1, kSchemaV2, kSchemaV3, kSchemaV4};
  for (int v = version; v < kSchemaVersion; ++v) {
    exec("BEGIN IMMEDIATE");
    exec(steps[static_cast<std::size_t>(v)]);
    exec("PRAGMA user_version=" + std::to_string(v + 1));
    exec("COMMIT");
  }
  auto prep = [&](const char* sql, sqlite3_stmt** out) {
    if (sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, out, nullptr) != SQLITE_OK) fail("preparing statements");
  };
  // Whole rows: every column is written, so REPLACE is the upsert.
  prep("INSERT OR REPLACE INTO segment_state VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)", &put_state_);
  prep("INSERT OR REPLACE INTO source_cursor VALUES(?,?,?,?,?,?,?,?)", &put_cursor_);
  prep("INSERT INTO maintenance VALUES(?,?,?)", &put_maint_);
  prep("INSERT INTO audit VALUES(?,?,?,?,?,?,?,?)", &put_audit_);
  prep("INSERT INTO measurement VALUES(?,?,?,?,?,?,?)", &put_meas_);
}

Store::~Store() { close(); }

void Store::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw StoreError(path_ + ": " + msg + " (in: " + sql.substr(0, 60) + ")");
  }
}

Calibration Store::load_calibration(std::int64_t id) {
  sqlite3_stmt* st = nullptr;
  const char* sql = id > 0 ? "SELECT calibration_id, law, params_p10, params_p50, params_p90, load_exponent, "
                             "breakage_law, breakage_params FROM calibration WHERE calibration_id=?"
                           : "SELECT calibration_id, law, params_p10, params_p50, params_p90, load_exponent, "
                             "breakage_law, breakage_params FROM calibration ORDER BY calibration_id DESC LIMIT 1";
  if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK) fail("reading the calibration table");
  if (id > 0) sqlite3_bind_int64(st, 1, id);
  if (sqlite3_step(st) != SQLITE_ROW) {
    sqlite3_finalize(st);
    throw StoreError(path_ + ": no calibration" + (id > 0 ? " with calibration_id " + std::to_string(id) : "") +
                     " in table `calibration`; run `tracksettle-offline fit --store " + path_ +
                     "` (or insert one) before starting the runtime");
  }
  auto text = [&](int col) {
    const unsigned char* t = sqlite3_column_text(st, col);
    return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
  };
  Calibration c;
  c.id = sqlite3_column_int64(st, 0);
  const std::string law = text(1);
  laws::Family f;
  std::string err;
  if (!laws::parse_family(law, f) || f == laws::Family::BreakageHyperbolic || f == laws::Family::BreakageLog) {
    err = "unknown settlement law \"" + law + "\"";
  }
  for (int b = 0; b < 3 && err.empty(); ++b) err = laws::Law::parse(f, text(2 + b), c.settlement[static_cast<std::size_t>(b)]);
  c.load_exponent = sqlite3_column_double(st, 5);
  if (err.empty() && !(c.load_exponent >= 0.0 && c.load_exponent < 20.0)) err = "load_exponent out of range";
  const std::string blaw = text(6);
  if (err.empty() && !blaw.empty()) {
    laws::Family bf;
    if (!laws::parse_family(blaw, bf) || (bf != laws::Family::BreakageHyperbolic && bf != laws::Family::BreakageLog)) {
      err = "unknown breakage law \"" + blaw + "\"";
    } else {
      err = laws::Law::parse(bf, text(7), c.breakage);
      c.has_breakage = err.empty();
    }
  }
  sqlite3_finalize(st);
  if (err.empty()) err = read_calibration_factors(db_, c.id, c.load_exponent, c.factors, c.has_factors);
  if (!err.empty()) throw StoreError(path_ + ": calibration " + std::to_string(c.id) + ": " + err);
  return c;
}

void Store::load(Engine& engine) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT COUNT(*) FROM segments", -1, &st, nullptr) != SQLITE_OK) fail("counting segments");
  if (sqlite3_step(st) == SQLITE_ROW) engine.reserve_segments(static_cast<std::size_t>(sqlite3_column_int64(st, 0)));
  sqlite3_finalize(st);
  if (sqlite3_prepare_v2(db_,
                         "SELECT s.segment_id, s.line, s.chainage_from_m, s.chainage_to_m, s.warning_mm, s.limit_mm, "
                         "t.axles_total, t.settlement_p10_mm, t.settlement_mm, t.settlement_p90_mm, "
                         "t.breakage_cycles, t.rate_cycles_per_s, t.mean_factor, t.factor_weight, t.last_utime, "
                         "t.pending_cycles, t.last_maintenance_utime, t.last_maintenance_kind, t.last_heard_unix_s, "
                         "t.measurements, t.measurement_info_a, t.measurement_info_b, t.last_measurement_utime "
                         "FROM segments s LEFT JOIN segment_state t USING(segment_id) ORDER BY s.segment_id",
                         -1, &st, nullptr) != SQLITE_OK) {
    fail("reading segments");
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    Segment s;
    s.id = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    if (!valid_id(s.id)) {
      sqlite3_finalize(st);
      throw StoreError(path_ + ": segments: segment_id \"" + s.id +
                       "\" must have 1-63 characters, none of them a control character");
    }
    const unsigned char* line = sqlite3_column_text(st, 1);
    s.line = line ? reinterpret_cast<const char*>(line) : "";
    s.chainage_from_m = sqlite3_column_double(st, 2);
    s.chainage_to_m = sqlite3_column_double(st, 3);
    s.warning_mm = sqlite3_column_double(st, 4);
    s.limit_mm = sqlite3_column_double(st, 5);
    if (sqlite3_column_type(st, 6) != SQLITE_NULL) {
      s.axles_total = sqlite3_column_int64(st, 6);
      for (int b = 0; b < 3; ++b) s.settlement_mm[static_cast<std::size_t>(b)] = sqlite3_column_double(st, 7 + b);
      s.breakage_cycles = sqlite3_column_double(st, 10);
      s.rate_cycles_per_s = sqlite3_column_double(st, 11);
      s.mean_factor = sqlite3_column_double(st, 12);
      s.factor_weight = sqlite3_column_double(st, 13);
      s.last_utime = sqlite3_column_int64(st, 14);
      s.pending_cycles = sqlite3_column_double(st, 15);
      s.last_maintenance_utime = sqlite3_column_int64(st, 16);
      const int kind = sqlite3_column_int(st, 17);
      s.last_maintenance_kind = kind == 1 || kind == 2 ? static_cast<MaintenanceKind>(kind) : MaintenanceKind::None;
      s.last_receipt_wall_s = sqlite3_column_double(st, 18);
      s.posterior.measurements = sqlite3_column_int(st, 19);
      s.posterior.info_a = sqlite3_column_double(st, 20);
      s.posterior.info_b = sqlite3_column_double(st, 21);
      s.last_measurement_utime = sqlite3_column_int64(st, 22);
    }
    engine.add_segment(s);
  }
  sqlite3_finalize(st);
  todo_seg_.reserve(engine.segments().size());
  todo_cur_.reserve(2 * engine.segments().size() + 64);
  // Room for two sources per segment before the cursors arrive, so loading them never regrows
  // (and never holds two copies of) the table.
  engine.reserve_cursors(2 * engine.segments().size() + 64);
  if (sqlite3_prepare_v2(db_, "SELECT source_id, segment_id, boot_id, seq, n_bins, axle_load_t, axles, last_heard_unix_s FROM source_cursor",
                         -1, &st, nullptr) != SQLITE_OK) {
    fail("reading source cursors");
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    Cursor c;
    c.source_id = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    c.segment_id = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
    c.boot_id = sqlite3_column_int64(st, 2);
    c.seq = sqlite3_column_int64(st, 3);
    c.n_bins = sqlite3_column_int(st, 4);
    c.last_receipt_wall_s = sqlite3_column_double(st, 7);
    const int nl = sqlite3_column_bytes(st, 5), na = sqlite3_column_bytes(st, 6);
    if (c.n_bins < 0 || c.n_bins > kMaxBins || nl != c.n_bins * 4 || na != c.n_bins * 8) {
      sqlite3_finalize(st);
      throw StoreError(path_ + ": source_cursor: corrupt row for source " + c.source_id);
    }
    std::array<float, kMaxBins> loads{};
    std::array<std::int64_t, kMaxBins> axles{};
    if (c.n_bins > 0) {
      std::memcpy(loads.data(), sqlite3_column_blob(st, 5), static_cast<std::size_t>(nl));
      std::memcpy(axles.data(), sqlite3_column_blob(st, 6), static_cast<std::size_t>(na));
    }
    engine.add_cursor(c, loads.data(), axles.data());
  }
  sqlite3_finalize(st);
}

void Store::step_in_commit(sqlite3_stmt* st, const char* what) {
  const int rc = sqlite3_step(st);
  sqlite3_reset(st);
  if (rc == SQLITE_DONE) return;
  exec("ROLLBACK");
  in_flight_ = false;
  fail(what);
}

void Store::write_segment(const Engine& engine, const Segment& s) {
  sqlite3_stmt* st = put_state_;
  sqlite3_bind_text(st, 1, s.id.data(), static_cast<int>(s.id.size()), SQLITE_STATIC);
  sqlite3_bind_int64(st, 2, engine.calibration().id);
  sqlite3_bind_int64(st, 3, s.axles_total);
  sqlite3_bind_double(st, 4, engine.equivalent_cycles(s));
  for (int b = 0; b < 3; ++b) sqlite3_bind_double(st, 5 + b, s.settlement_mm[static_cast<std::size_t>(b)]);
  sqlite3_bind_double(st, 8, s.breakage_cycles);
  sqlite3_bind_double(st, 9, s.rate_cycles_per_s);
  sqlite3_bind_double(st, 10, s.mean_factor);
  sqlite3_bind_double(st, 11, s.factor_weight);
  sqlite3_bind_int64(st, 12, s.last_utime);
  sqlite3_bind_double(st, 13, s.pending_cycles);
  sqlite3_bind_int64(st, 14, s.last_maintenance_utime);
  sqlite3_bind_int(st, 15, static_cast<int>(s.last_maintenance_kind));
  sqlite3_bind_double(st, 16, s.last_receipt_wall_s);
  sqlite3_bind_int(st, 17, s.posterior.measurements);
  sqlite3_bind_double(st, 18, s.posterior.info_a);
  sqlite3_bind_double(st, 19, s.posterior.info_b);
  for (int q = 0; q < 3; ++q) sqlite3_bind_double(st, 20 + q, s.posterior.theta[static_cast<std::size_t>(q)]);
  sqlite3_bind_int64(st, 23, s.last_measurement_utime);
  step_in_commit(st, "writing segment state");
}

void Store::write_cursor(const Engine& engine, const Cursor& c) {
  sqlite3_stmt* st = put_cursor_;
  sqlite3_bind_text(st, 1, c.source_id.data(), static_cast<int>(c.source_id.size()), SQLITE_STATIC);
  sqlite3_bind_text(st, 2, c.segment_id.data(), static_cast<int>(c.segment_id.size()), SQLITE_STATIC);
  sqlite3_bind_int64(st, 3, c.boot_id);
  sqlite3_bind_int64(st, 4, c.seq);
  sqlite3_bind_int(st, 5, c.n_bins);
  sqlite3_bind_blob(st, 6, engine.loads(c), c.n_bins * 4, SQLITE_STATIC);
  sqlite3_bind_blob(st, 7, engine.axles(c), c.n_bins * 8, SQLITE_STATIC);
  sqlite3_bind_double(st, 8, c.last_receipt_wall_s);
  step_in_commit(st, "writing source cursors");
}

void Store::begin_commit(Engine& engine) {
  if (in_flight_) return;
  exec("BEGIN IMMEDIATE");
  in_flight_ = true;
  engine_ = &engine;
  todo_seg_.clear();
  todo_cur_.clear();
  seg_pos_ = cur_pos_ = 0;
  auto& segs = engine.segments();
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (!segs[i].dirty) continue;
    segs[i].dirty = false;
    segs[i].pending = true;
    todo_seg_.push_back(static_cast<std::uint32_t>(i));
  }
  auto& curs = engine.cursors();
  for (std::size_t i = 0; i < curs.size(); ++i) {
    if (!curs[i].dirty) continue;
    curs[i].dirty = false;
    curs[i].pending = true;
    todo_cur_.push_back(static_cast<std::uint32_t>(i));
  }
  audit_count_ = engine.audit().size();
  maint_count_ = engine.maintenance_log().size();
  meas_count_ = engine.measurement_log().size();
}

void Store::before_change(Segment& s, Cursor* c) {
  if (!in_flight_) return;
  if (s.pending) {
    write_segment(*engine_, s);
    s.pending = false;
  }
  if (c && c->pending) {
    write_cursor(*engine_, *c);
    c->pending = false;
  }
}

bool Store::continue_commit(Engine& engine, std::size_t max_rows) {
  if (!in_flight_) return true;
  std::size_t rows = 0;
  for (; seg_pos_ < todo_seg_.size() && rows < max_rows; ++seg_pos_) {
    Segment& s = engine.segments()[todo_seg_[seg_pos_]];
    if (!s.pending) continue;  // written by before_change
    write_segment(engine, s);
    s.pending = false;
    ++rows;
  }
  for (; cur_pos_ < todo_cur_.size() && rows < max_rows; ++cur_pos_) {
    Cursor& c = engine.cursors()[todo_cur_[cur_pos_]];
    if (!c.pending) continue;
    write_cursor(engine, c);
    c.pending = false;
    ++rows;
  }
  if (seg_pos_ < todo_seg_.size() || cur_pos_ < todo_cur_.size()) return false;
  // The increments applied before the commit began, and only those.
  std::vector<AuditEntry>& audit = engine.audit();
  for (std::size_t i = 0; i < audit_count_; ++i) {
    const AuditEntry& a = audit[i];
    sqlite3_stmt* st = put_audit_;
    const Cursor& c = engine.cursors()[a.cursor];
    const Segment& s = engine.segments()[a.segment];
    sqlite3_bind_int64(st, 1, a.utime);
    sqlite3_bind_text(st, 2, c.source_id.data(), static_cast<int>(c.source_id.size()), SQLITE_STATIC);
    sqlite3_bind_text(st, 3, s.id.data(), static_cast<int>(s.id.size()), SQLITE_STATIC);
    sqlite3_bind_int64(st, 4, a.boot_id);
    sqlite3_bind_int64(st, 5, a.seq);
    sqlite3_bind_int64(st, 6, a.axles);
    sqlite3_bind_double(st, 7, a.cycles);
    sqlite3_bind_double(st, 8, a.settlement_mm);
    step_in_commit(st, "writing the audit log");
  }
  // The maintenance events applied before the commit began: in the transaction that holds the
  // state they produced (a crash keeps both or neither).
  std::vector<MaintenanceEntry>& maint = engine.maintenance_log();
  for (std::size_t i = 0; i < maint_count_; ++i) {
    const MaintenanceEntry& m = maint[i];
    const Segment& s = engine.segments()[m.segment];
    sqlite3_stmt* st = put_maint_;
    const char* kind = maintenance_kind_name(m.kind);
    sqlite3_bind_text(st, 1, s.id.data(), static_cast<int>(s.id.size()), SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, m.utime);
    sqlite3_bind_text(st, 3, kind, -1, SQLITE_STATIC);
    step_in_commit(st, "writing the maintenance log");
  }
  // Likewise the measurements, with the posterior they produced.
  std::vector<MeasurementEntry>& meas = engine.measurement_log();
  for (std::size_t i = 0; i < meas_count_; ++i) {
    const MeasurementEntry& m = meas[i];
    const Segment& s = engine.segments()[m.segment];
    sqlite3_stmt* st = put_meas_;
    const std::string_view src = m.source_id();
    sqlite3_bind_text(st, 1, s.id.data(), static_cast<int>(s.id.size()), SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, m.utime);
    sqlite3_bind_text(st, 3, src.data(), static_cast<int>(src.size()), SQLITE_STATIC);
    sqlite3_bind_text(st, 4, measurement_kind_name(m.kind), -1, SQLITE_STATIC);
    sqlite3_bind_double(st, 5, m.settlement_mm);
    sqlite3_bind_double(st, 6, m.sigma_mm);
    sqlite3_bind_double(st, 7, m.forecast_mm);
    step_in_commit(st, "writing the measurement log");
  }
  exec("COMMIT");
  in_flight_ = false;
  meas.erase(meas.begin(), meas.begin() + static_cast<std::ptrdiff_t>(meas_count_));
  meas_count_ = 0;
  // Keep the entries added meanwhile (no allocation: erase within capacity).
  audit.erase(audit.begin(), audit.begin() + static_cast<std::ptrdiff_t>(audit_count_));
  audit_count_ = 0;
  maint.erase(maint.begin(), maint.begin() + static_cast<std::ptrdiff_t>(maint_count_));
  maint_count_ = 0;
  return true;
}

void Store::commit(Engine& engine) {
  if (in_flight_) continue_commit(engine, static_cast<std::size_t>(-1));
  begin_commit(engine);
  continue_commit(engine, static_cast<std::size_t>(-1));
}

void Store::checkpoint() { exec("PRAGMA wal_checkpoint(TRUNCATE)"); }

}  // namespace ts::runtime
