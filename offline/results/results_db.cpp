#include "results/results_db.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <utility>

namespace ts::results {
namespace {

// The columns of each table at the current version, in order. A migration adds the missing
// ones to an older table (ALTER TABLE ... ADD COLUMN), so a v0 database keeps its rows.
struct Column {
  const char* name;
  const char* type;
};
const std::vector<Column> kRunColumns = {
    {"run_id", "TEXT PRIMARY KEY"}, {"deviator_kpa", "REAL"}, {"confining_kpa", "REAL"}, {"frequency_hz", "REAL"},
    {"min_stress_kpa", "REAL"}, {"cycles_planned", "INTEGER"}, {"cycles_done", "INTEGER"}, {"status", "TEXT"},
    {"config_toml", "TEXT"}, {"config_fingerprint", "TEXT"}, {"code_version", "TEXT"}, {"campaign", "TEXT"},
    {"sample_seed", "INTEGER"}, {"ballast_height_m", "REAL"}, {"plate_width_m", "REAL"}, {"box_width_m", "REAL"},
    {"settings_json", "TEXT"}, {"started_utc", "TEXT"}, {"finished_utc", "TEXT"}, {"wall_s", "REAL"}, {"error", "TEXT"}};
const std::vector<Column> kCycleColumns = {
    {"run_id", "TEXT"}, {"cycle", "INTEGER"}, {"settlement_mm", "REAL"}, {"broken_bond_fraction", "REAL"},
    {"ballast_compression_mm", "REAL"}, {"axial_strain_pct", "REAL"}, {"subgrade_settlement_mm", "REAL"},
    {"broken_bonds", "INTEGER"}, {"peak_contact_force_n", "REAL"}, {"mean_contact_force_n", "REAL"},
    {"plate_stress_max_kpa", "REAL"}, {"plate_stress_min_kpa", "REAL"}, {"input_work_j", "REAL"},
    {"energy_residual_rel", "REAL"}, {"time_s", "REAL"}, {"wall_s", "REAL"}, {"coupled_energy_residual_rel", "REAL"}};

class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql, const std::string& path) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st_, nullptr) != SQLITE_OK) fail("preparing " + sql.substr(0, 60));
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int k, double v) {
    sqlite3_bind_double(st_, k, v);
    return *this;
  }
  Stmt& bind(int k, std::int64_t v) {
    sqlite3_bind_int64(st_, k, v);
    return *this;
  }
  Stmt& bind(int k, const std::string& v) {
    sqlite3_bind_text(st_, k, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  // Binds the next parameter (1, 2, ... after each reset).
  template <class T>
  Stmt& add(const T& v) {
    return bind(++next_, v);
  }
  bool row() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) fail("step");
    return false;
  }
  void run() {
    row();
    reset();
  }
  void reset() {
    next_ = 0;
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }
  double real(int c) const {
    return sqlite3_column_type(st_, c) == SQLITE_NULL ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(st_, c);
  }
  std::int64_t integer(int c) const { return sqlite3_column_int64(st_, c); }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(st_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": results database: " + what + ": " + sqlite3_errmsg(db_));
  }

 private:
  sqlite3* db_;
  std::string path_;
  sqlite3_stmt* st_ = nullptr;
  int next_ = 0;
};

std::vector<std::string> table_columns(sqlite3* db, const std::string& table, const std::string& path) {
  Stmt st(db, "PRAGMA table_info(" + table + ")", path);
  std::vector<std::string> out;
  while (st.row()) out.push_back(st.text(1));
  return out;
}

std::string create_sql(const std::string& table, const std::vector<Column>& cols, const std::string& extra = "") {
  std::string s = "CREATE TABLE IF NOT EXISTS " + table + "(";
  for (std::size_t k = 0; k < cols.size(); ++k) s += (k ? ", " : "") + std::string(cols[k].name) + " " + cols[k].type;
  return s + extra + ")";
}

// A transaction that rolls back unless committed (an exception on the way leaves nothing).
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& path) : db_(db), path_(path) {
    if (sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK)
      throw std::runtime_error(path_ + ": results database: cannot begin a transaction: " + sqlite3_errmsg(db_));
  }
  void commit() {
    if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK)
      throw std::runtime_error(path_ + ": results database: commit failed: " + sqlite3_errmsg(db_));
    done_ = true;
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

 private:
  sqlite3* db_;
  std::string path_;
  bool done_ = false;
};

}  // namespace

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

ResultsDb::ResultsDb(ResultsDb&& o) noexcept : db_(std::exchange(o.db_, nullptr)), path_(std::move(o.path_)) {}
ResultsDb& ResultsDb::operator=(ResultsDb&& o) noexcept {
  std::swap(db_, o.db_);
  std::swap(path_, o.path_);
  return *this;
}
ResultsDb::~ResultsDb() { sqlite3_close(db_); }

void ResultsDb::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "error";
    sqlite3_free(err);
    throw std::runtime_error(path_ + ": results database: " + msg);
  }
}

int ResultsDb::schema_version() const {
  Stmt st(db_, "PRAGMA user_version", path_);
  return st.row() ? static_cast<int>(st.integer(0)) : 0;
}

ResultsDb ResultsDb::open(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot open the results database: " + msg);
  }
  ResultsDb r(db, path);
  sqlite3_busy_timeout(db, 30000);  // several writers (a campaign) wait for each other
  r.exec("PRAGMA journal_mode=WAL");
  r.exec("PRAGMA synchronous=FULL");  // a committed cycle survives a power cut
  r.migrate();
  return r;
}

ResultsDb ResultsDb::open_read(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot open the results database: " + msg);
  }
  ResultsDb r(db, path);
  sqlite3_busy_timeout(db, 30000);
  int v = 0;
  try {
    v = r.schema_version();
  } catch (const std::runtime_error&) {
    throw std::runtime_error(path + ": not an SQLite database");
  }
  if (v > kSchemaVersion)
    throw std::runtime_error(path + ": results database schema version " + std::to_string(v) +
                             " is newer than this build's " + std::to_string(kSchemaVersion));
  return r;
}

void ResultsDb::migrate() {
  int v = 0;
  try {
    v = schema_version();
  } catch (const std::runtime_error&) {
    throw std::runtime_error(path_ + ": not an SQLite database");
  }
  if (v > kSchemaVersion)
    throw std::runtime_error(path_ + ": results database schema version " + std::to_string(v) +
                             " is newer than this build's " + std::to_string(kSchemaVersion) + "; nothing was changed");
  if (v == kSchemaVersion) return;
  Transaction tx(db_, path_);
  // 0 -> 1: the contract tables get their new columns (kept rows read NULL there), the rest is new.
  for (const auto& [table, cols] : {std::pair{std::string("runs"), &kRunColumns}, std::pair{std::string("cycles"), &kCycleColumns}}) {
    std::vector<std::string> have = table_columns(db_, table, path_);
    if (have.empty()) {
      exec(create_sql(table, *cols));
      continue;
    }
    for (const char* contract : table == "runs" ? std::vector<const char*>{"run_id", "deviator_kpa", "confining_kpa", "frequency_hz"}
                                                : std::vector<const char*>{"run_id", "cycle", "settlement_mm", "broken_bond_fraction"}) {
      if (std::find(have.begin(), have.end(), contract) == have.end())
        throw std::runtime_error(path_ + ": table " + table + " lacks the contract column " + contract + "; nothing was changed");
    }
    for (const Column& c : *cols) {
      if (std::find(have.begin(), have.end(), c.name) != have.end()) continue;
      exec("ALTER TABLE " + table + " ADD COLUMN " + c.name + " " + c.type);
    }
  }
  // (run_id, cycle) is unique: a resume replaces the rows after its checkpoint.
  exec("CREATE UNIQUE INDEX IF NOT EXISTS cycles_run_cycle ON cycles(run_id, cycle)");
  exec("CREATE TABLE IF NOT EXISTS hysteresis(run_id TEXT, cycle INTEGER, sample INTEGER, time_s REAL, "
       "plate_stress_kpa REAL, axial_strain_pct REAL, PRIMARY KEY(run_id, cycle, sample))");
  exec("CREATE TABLE IF NOT EXISTS stages(run_id TEXT, stage INTEGER, name TEXT, steps INTEGER, sim_time_s REAL, "
       "wall_s REAL, note TEXT, PRIMARY KEY(run_id, stage))");
  exec("CREATE TABLE IF NOT EXISTS snapshots(run_id TEXT, cycle INTEGER, kind TEXT, path TEXT, "
       "PRIMARY KEY(run_id, cycle, kind))");
  // 1 -> 2: the campaign tables.
  exec("CREATE TABLE IF NOT EXISTS campaigns(name TEXT PRIMARY KEY, plan_file TEXT, plan_toml TEXT, design TEXT, "
       "cases INTEGER, code_version TEXT, created_utc TEXT, status TEXT)");
  exec("CREATE TABLE IF NOT EXISTS campaign_tasks(campaign TEXT, task_id TEXT, seq INTEGER, kind TEXT, run_id TEXT, depends_on TEXT, "
       "point INTEGER, sample_seed INTEGER, params_json TEXT, config_toml TEXT, status TEXT, attempts INTEGER, "
       "exit_code INTEGER, error TEXT, worker TEXT, cycles_done INTEGER, cycles_planned INTEGER, wall_s REAL, "
       "PRIMARY KEY(campaign, task_id))");
  exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
  tx.commit();
}

namespace {
RunRecord run_from(const Stmt& st) {
  RunRecord r;
  int c = 0;
  r.run_id = st.text(c++);
  r.deviator_kpa = st.real(c++);
  r.confining_kpa = st.real(c++);
  r.frequency_hz = st.real(c++);
  r.min_stress_kpa = st.real(c++);
  r.cycles_planned = st.integer(c++);
  r.cycles_done = st.integer(c++);
  r.status = st.text(c++);
  r.config_toml = st.text(c++);
  r.config_fingerprint = st.text(c++);
  r.code_version = st.text(c++);
  r.campaign = st.text(c++);
  r.sample_seed = st.integer(c++);
  r.ballast_height_m = st.real(c++);
  r.plate_width_m = st.real(c++);
  r.box_width_m = st.real(c++);
  r.settings_json = st.text(c++);
  r.started_utc = st.text(c++);
  r.finished_utc = st.text(c++);
  r.wall_s = st.real(c++);
  r.error = st.text(c++);
  return r;
}
// A version-0 row: the contract's four columns only.
RunRecord run_from_v0(const Stmt& st) {
  RunRecord r;
  r.run_id = st.text(0);
  r.deviator_kpa = st.real(1);
  r.confining_kpa = st.real(2);
  r.frequency_hz = st.real(3);
  r.status = "";
  return r;
}
std::string run_columns(bool v0) {
  if (v0) return "run_id, deviator_kpa, confining_kpa, frequency_hz";
  std::string s;
  for (std::size_t k = 0; k < kRunColumns.size(); ++k) s += (k ? ", " : "") + std::string(kRunColumns[k].name);
  return s;
}
}  // namespace

std::optional<RunRecord> ResultsDb::find_run(const std::string& run_id) const {
  const bool v0 = schema_version() < 1;
  Stmt st(db_, "SELECT " + run_columns(v0) + " FROM runs WHERE run_id = ?", path_);
  st.bind(1, run_id);
  if (!st.row()) return std::nullopt;
  return v0 ? run_from_v0(st) : run_from(st);
}

void ResultsDb::put_run(const RunRecord& r) {
  std::string q = "INSERT OR REPLACE INTO runs(" + run_columns(false) + ") VALUES(";
  for (std::size_t k = 0; k < kRunColumns.size(); ++k) q += k ? ", ?" : "?";
  Stmt st(db_, q + ")", path_);
  st.add(r.run_id).add(r.deviator_kpa).add(r.confining_kpa).add(r.frequency_hz);
  st.add(r.min_stress_kpa).add(r.cycles_planned).add(r.cycles_done).add(r.status);
  st.add(r.config_toml).add(r.config_fingerprint).add(r.code_version).add(r.campaign);
  st.add(r.sample_seed).add(r.ballast_height_m).add(r.plate_width_m).add(r.box_width_m);
  st.add(r.settings_json).add(r.started_utc).add(r.finished_utc).add(r.wall_s).add(r.error);
  st.run();
}

void ResultsDb::set_status(const std::string& run_id, const std::string& status, std::int64_t cycles_done, double wall_s,
                           const std::string& error) {
  Stmt st(db_, "UPDATE runs SET status = ?, cycles_done = ?, wall_s = ?, error = ?, finished_utc = ? WHERE run_id = ?", path_);
  st.bind(1, status).bind(2, cycles_done).bind(3, wall_s).bind(4, error);
  st.bind(5, status == "running" ? std::string() : utc_now()).bind(6, run_id);
  st.run();
}

void ResultsDb::put_cycles(const std::string& run_id, const std::vector<CycleRecord>& rows) {
  if (rows.empty()) return;
  Transaction tx(db_, path_);
  std::string q = "INSERT OR REPLACE INTO cycles(";
  for (std::size_t k = 0; k < kCycleColumns.size(); ++k) q += (k ? ", " : "") + std::string(kCycleColumns[k].name);
  q += ") VALUES(";
  for (std::size_t k = 0; k < kCycleColumns.size(); ++k) q += k ? ", ?" : "?";
  Stmt st(db_, q + ")", path_);
  for (const CycleRecord& r : rows) {
    st.add(run_id).add(r.cycle).add(r.settlement_mm).add(r.broken_bond_fraction);
    st.add(r.ballast_compression_mm).add(r.axial_strain_pct).add(r.subgrade_settlement_mm);
    st.add(r.broken_bonds).add(r.peak_contact_force_n).add(r.mean_contact_force_n);
    st.add(r.plate_stress_max_kpa).add(r.plate_stress_min_kpa).add(r.input_work_j);
    st.add(r.energy_residual_rel).add(r.time_s).add(r.wall_s).add(r.coupled_energy_residual_rel);
    st.run();
  }
  tx.commit();
}

void ResultsDb::put_hysteresis(const std::string& run_id, const std::vector<HysteresisSample>& rows) {
  if (rows.empty()) return;
  Transaction tx(db_, path_);
  Stmt st(db_, "INSERT OR REPLACE INTO hysteresis(run_id, cycle, sample, time_s, plate_stress_kpa, axial_strain_pct) "
               "VALUES(?, ?, ?, ?, ?, ?)", path_);
  for (const HysteresisSample& h : rows) {
    st.bind(1, run_id).bind(2, h.cycle).bind(3, h.sample).bind(4, h.time_s).bind(5, h.plate_stress_kpa).bind(6, h.axial_strain_pct);
    st.run();
  }
  tx.commit();
}

void ResultsDb::put_stage(const std::string& run_id, const StageRecord& s) {
  Stmt st(db_, "INSERT OR REPLACE INTO stages(run_id, stage, name, steps, sim_time_s, wall_s, note) VALUES(?, ?, ?, ?, ?, ?, ?)",
          path_);
  st.bind(1, run_id).bind(2, s.stage).bind(3, s.name).bind(4, s.steps).bind(5, s.sim_time_s).bind(6, s.wall_s).bind(7, s.note);
  st.run();
}

void ResultsDb::put_snapshot(const std::string& run_id, const SnapshotRecord& s) {
  Stmt st(db_, "INSERT OR REPLACE INTO snapshots(run_id, cycle, kind, path) VALUES(?, ?, ?, ?)", path_);
  st.bind(1, run_id).bind(2, s.cycle).bind(3, s.kind).bind(4, s.path);
  st.run();
}

void ResultsDb::truncate_after(const std::string& run_id, std::int64_t cycle, double hysteresis_time_s) {
  Transaction tx(db_, path_);
  {
    Stmt st(db_, "DELETE FROM hysteresis WHERE run_id = ? AND cycle > ? AND time_s > ?", path_);
    st.add(run_id).add(cycle).add(hysteresis_time_s);
    st.run();
  }
  for (const char* table : {"cycles", "snapshots"}) {
    Stmt st(db_, std::string("DELETE FROM ") + table + " WHERE run_id = ? AND cycle > ?", path_);
    st.bind(1, run_id).bind(2, cycle);
    st.run();
  }
  tx.commit();
}

std::vector<StoredRun> ResultsDb::read_runs(const std::vector<std::string>& only) const {
  const bool v0 = schema_version() < 1;
  std::vector<StoredRun> out;
  {
    Stmt st(db_, "SELECT " + run_columns(v0) + " FROM runs ORDER BY run_id", path_);
    while (st.row()) {
      StoredRun s;
      s.run = v0 ? run_from_v0(st) : run_from(st);
      if (only.empty() || std::find(only.begin(), only.end(), s.run.run_id) != only.end()) out.push_back(std::move(s));
    }
  }
  for (const std::string& want : only) {
    if (std::none_of(out.begin(), out.end(), [&](const StoredRun& r) { return r.run.run_id == want; }))
      throw std::runtime_error(path_ + ": --runs: no run \"" + want + "\" in table runs");
  }
  Stmt st(db_, "SELECT cycle, settlement_mm, broken_bond_fraction FROM cycles WHERE run_id = ? ORDER BY cycle", path_);
  for (StoredRun& s : out) {
    st.bind(1, s.run.run_id);
    while (st.row()) {
      s.cycle.push_back(st.real(0));
      s.settlement_mm.push_back(st.real(1));
      s.broken_bond_fraction.push_back(st.real(2));
    }
    st.reset();
  }
  return out;
}

std::vector<CycleRecord> ResultsDb::read_cycles(const std::string& run_id) const {
  std::string q = "SELECT ";
  for (std::size_t k = 1; k < kCycleColumns.size(); ++k) q += (k > 1 ? ", " : "") + std::string(kCycleColumns[k].name);
  Stmt st(db_, q + " FROM cycles WHERE run_id = ? ORDER BY cycle", path_);
  st.bind(1, run_id);
  std::vector<CycleRecord> out;
  while (st.row()) {
    CycleRecord r;
    int c = 0;
    r.cycle = st.integer(c++);
    r.settlement_mm = st.real(c++);
    r.broken_bond_fraction = st.real(c++);
    r.ballast_compression_mm = st.real(c++);
    r.axial_strain_pct = st.real(c++);
    r.subgrade_settlement_mm = st.real(c++);
    r.broken_bonds = st.integer(c++);
    r.peak_contact_force_n = st.real(c++);
    r.mean_contact_force_n = st.real(c++);
    r.plate_stress_max_kpa = st.real(c++);
    r.plate_stress_min_kpa = st.real(c++);
    r.input_work_j = st.real(c++);
    r.energy_residual_rel = st.real(c++);
    r.time_s = st.real(c++);
    r.wall_s = st.real(c++);
    r.coupled_energy_residual_rel = st.real(c++);
    out.push_back(r);
  }
  return out;
}

std::optional<CampaignRecord> ResultsDb::find_campaign(const std::string& name) const {
  if (schema_version() < 2) return std::nullopt;
  Stmt st(db_, "SELECT name, plan_file, plan_toml, design, cases, code_version, created_utc, status FROM campaigns WHERE name = ?", path_);
  st.bind(1, name);
  if (!st.row()) return std::nullopt;
  CampaignRecord c;
  c.name = st.text(0);
  c.plan_file = st.text(1);
  c.plan_toml = st.text(2);
  c.design = st.text(3);
  c.cases = st.integer(4);
  c.code_version = st.text(5);
  c.created_utc = st.text(6);
  c.status = st.text(7);
  return c;
}

std::vector<std::string> ResultsDb::campaign_names() const {
  std::vector<std::string> out;
  if (schema_version() < 2) return out;
  Stmt st(db_, "SELECT name FROM campaigns ORDER BY created_utc, name", path_);
  while (st.row()) out.push_back(st.text(0));
  return out;
}

void ResultsDb::put_campaign(const CampaignRecord& c) {
  Stmt st(db_, "INSERT OR REPLACE INTO campaigns(name, plan_file, plan_toml, design, cases, code_version, created_utc, status) "
               "VALUES(?, ?, ?, ?, ?, ?, ?, ?)", path_);
  st.add(c.name).add(c.plan_file).add(c.plan_toml).add(c.design).add(c.cases).add(c.code_version).add(c.created_utc).add(c.status);
  st.run();
}

void ResultsDb::set_campaign_status(const std::string& name, const std::string& status) {
  Stmt st(db_, "UPDATE campaigns SET status = ? WHERE name = ?", path_);
  st.bind(1, status).bind(2, name);
  st.run();
}

namespace {
const char* kTaskColumns =
    "campaign, task_id, seq, kind, run_id, depends_on, point, sample_seed, params_json, config_toml, status, attempts, exit_code, "
    "error, worker, cycles_done, cycles_planned, wall_s";
void put_task(sqlite3* db, const std::string& path, const TaskRecord& t) {
  Stmt st(db, std::string("INSERT OR REPLACE INTO campaign_tasks(") + kTaskColumns + ") VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", path);
  st.add(t.campaign).add(t.task_id).add(t.seq).add(t.kind).add(t.run_id).add(t.depends_on).add(t.point).add(t.sample_seed);
  st.add(t.params_json).add(t.config_toml).add(t.status).add(t.attempts).add(t.exit_code).add(t.error).add(t.worker);
  st.add(t.cycles_done).add(t.cycles_planned).add(t.wall_s);
  st.run();
}
}  // namespace

void ResultsDb::create_campaign(const CampaignRecord& c, const std::vector<TaskRecord>& tasks) {
  Transaction tx(db_, path_);
  put_campaign(c);
  for (const TaskRecord& t : tasks) put_task(db_, path_, t);
  tx.commit();
}

void ResultsDb::put_tasks(const std::vector<TaskRecord>& tasks) {
  Transaction tx(db_, path_);
  for (const TaskRecord& t : tasks) put_task(db_, path_, t);
  tx.commit();
}

std::vector<TaskRecord> ResultsDb::read_tasks(const std::string& campaign) const {
  std::vector<TaskRecord> out;
  if (schema_version() < 2) return out;
  Stmt st(db_, std::string("SELECT ") + kTaskColumns + " FROM campaign_tasks WHERE campaign = ? ORDER BY seq", path_);
  st.bind(1, campaign);
  while (st.row()) {
    TaskRecord t;
    int c = 0;
    t.campaign = st.text(c++);
    t.task_id = st.text(c++);
    t.seq = st.integer(c++);
    t.kind = st.text(c++);
    t.run_id = st.text(c++);
    t.depends_on = st.text(c++);
    t.point = st.integer(c++);
    t.sample_seed = st.integer(c++);
    t.params_json = st.text(c++);
    t.config_toml = st.text(c++);
    t.status = st.text(c++);
    t.attempts = st.integer(c++);
    t.exit_code = st.integer(c++);
    t.error = st.text(c++);
    t.worker = st.text(c++);
    t.cycles_done = st.integer(c++);
    t.cycles_planned = st.integer(c++);
    t.wall_s = st.real(c++);
    out.push_back(std::move(t));
  }
  return out;
}

void ResultsDb::end_task(const TaskRecord& t, const std::string& case_db, const std::string& run_status) {
  // ATTACH and DETACH cannot run inside a transaction: attach first, copy in one transaction.
  bool attached = false;
  if (!case_db.empty() && !t.run_id.empty()) {
    Stmt st(db_, "ATTACH DATABASE ? AS casedb", path_);
    st.bind(1, case_db);
    st.run();
    attached = true;
  }
  struct Detach {
    ResultsDb* self;
    bool on;
    ~Detach() {
      if (on) sqlite3_exec(self->db_, "DETACH DATABASE casedb", nullptr, nullptr, nullptr);
    }
  } detach{this, attached};
  Transaction tx(db_, path_);
  if (attached) {
    bool has_run = false;
    {
      Stmt q(db_, "SELECT count(*) FROM casedb.sqlite_master WHERE type = 'table' AND name = 'runs'", path_);
      has_run = q.row() && q.integer(0) > 0;
    }
    if (has_run) {
      Stmt q(db_, "SELECT count(*) FROM casedb.runs WHERE run_id = ?", path_);
      q.bind(1, t.run_id);
      has_run = q.row() && q.integer(0) > 0;
    }
    if (has_run) {
      for (const char* table : {"runs", "cycles", "hysteresis", "stages", "snapshots"}) {
        Stmt del(db_, std::string("DELETE FROM main.") + table + " WHERE run_id = ?", path_);
        del.bind(1, t.run_id);
        del.run();
        // The columns both hold (the case database is written by the same build; an older one
        // may lack the newest columns, which then read NULL).
        std::vector<std::string> mine, theirs;
        for (auto& [schema, cols] : {std::pair{"main", &mine}, std::pair{"casedb", &theirs}}) {
          Stmt ti(db_, std::string("PRAGMA ") + schema + ".table_info(" + table + ")", path_);
          while (ti.row()) cols->push_back(ti.text(1));
        }
        std::string cols;
        for (const std::string& c : mine)
          if (std::find(theirs.begin(), theirs.end(), c) != theirs.end()) cols += (cols.empty() ? "" : ", ") + c;
        if (cols.empty()) continue;
        Stmt ins(db_, std::string("INSERT INTO main.") + table + "(" + cols + ") SELECT " + cols + " FROM casedb." + table +
                          " WHERE run_id = ?", path_);
        ins.bind(1, t.run_id);
        ins.run();
      }
      if (!run_status.empty()) {
        Stmt up(db_, "UPDATE main.runs SET status = ?, error = ? WHERE run_id = ?", path_);
        up.bind(1, run_status).bind(2, t.error).bind(3, t.run_id);
        up.run();
      }
    }
  }
  put_task(db_, path_, t);
  tx.commit();
}

}  // namespace ts::results
