// The results database of the offline model (SQLite): one owner for its schema, its
// `user_version` migrations and every read and write, as runtime/store.cpp is for the runtime.
//
// Contract (offline/calibrate/README.md, read by `fit --db`): tables
//   runs(run_id TEXT PRIMARY KEY, deviator_kpa REAL, confining_kpa REAL, frequency_hz REAL, ...)
//   cycles(run_id TEXT, cycle INTEGER, settlement_mm REAL, broken_bond_fraction REAL, ...)
// Columns are only ever added, never renamed. Every table and column is documented in
// offline/results/README.md.
//
// Versions (PRAGMA user_version): 0 = the bare contract tables (databases written by hand or by
// other tools: still readable, upgraded in place on the first write); 1 = run provenance,
// status and timings, per-cycle model outputs, stages, hysteresis samples, snapshots; 2 = the
// campaign tables (campaigns, campaign_tasks) of `tracksettle-offline campaign`.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace ts::results {

inline constexpr int kSchemaVersion = 2;

// One row of `runs` (the run's identity, load case, provenance and outcome).
struct RunRecord {
  std::string run_id;
  double deviator_kpa = 0.0, confining_kpa = 0.0, frequency_hz = 0.0;  // the contract
  double min_stress_kpa = 0.0;
  std::int64_t cycles_planned = 0, cycles_done = 0;
  std::string status = "running";  // running | stopped | finished | failed
  std::string config_toml;         // the configuration as run
  std::string config_fingerprint;  // of every input file and the build (checkpoint guard)
  std::string code_version;
  std::string campaign;            // empty: a single run
  std::int64_t sample_seed = 0;
  double ballast_height_m = 0.0, plate_width_m = 0.0, box_width_m = 0.0;
  std::string settings_json;       // steps per cycle, damping, mass scaling, subcycling ...
  std::string started_utc, finished_utc;
  double wall_s = 0.0;
  std::string error;
};

// One row of `cycles`: the state at the end of load cycle `cycle` (0: before the first).
struct CycleRecord {
  std::int64_t cycle = 0;
  double settlement_mm = 0.0;          // plate settlement (contract)
  double broken_bond_fraction = 0.0;   // of the bonds at the start of cycling (contract)
  double ballast_compression_mm = 0.0;
  double axial_strain_pct = 0.0;       // ballast compression / initial ballast height
  double subgrade_settlement_mm = 0.0;
  std::int64_t broken_bonds = 0;
  double peak_contact_force_n = 0.0, mean_contact_force_n = 0.0;  // per metre of thickness
  double plate_stress_max_kpa = 0.0, plate_stress_min_kpa = 0.0;
  double input_work_j = 0.0;           // per metre: plate + gravity + boundary work since cycling began
  double energy_residual_rel = 0.0;    // the DEM ledger's residual / its scale
  double coupled_energy_residual_rel = 0.0;  // coupled ledger's change since cycling began / input work
  double time_s = 0.0, wall_s = 0.0;
};

struct HysteresisSample {
  std::int64_t cycle = 0, sample = 0;
  double time_s = 0.0, plate_stress_kpa = 0.0, axial_strain_pct = 0.0;
};

struct StageRecord {
  std::int64_t stage = 0;
  std::string name;
  std::int64_t steps = 0;
  double sim_time_s = 0.0, wall_s = 0.0;
  std::string note;
};

struct SnapshotRecord {
  std::int64_t cycle = 0;
  std::string kind;  // "forces_svg", "bonds_svg", "dem_vtu", "fem_vtu"
  std::string path;  // relative to the run's output directory
};

// One row of `campaigns`: a campaign's plan as it was first run.
struct CampaignRecord {
  std::string name, plan_file, plan_toml, design, code_version, created_utc;
  std::string status = "running";  // running | stopped | finished (every task ended)
  std::int64_t cases = 0;
};

// One row of `campaign_tasks`: a sample to prepare or a case to run, and where it stands.
struct TaskRecord {
  std::string campaign, task_id;
  std::int64_t seq = 0;             // the task's place in the plan (the order it is handed out)
  std::string kind;                 // "sample" | "case"
  std::string run_id;               // case: its run in `runs`
  std::string depends_on;           // case: the task_id of its sample ("" none)
  std::int64_t point = -1, sample_seed = 0;
  std::string params_json, config_toml;  // case: the varied values, the TRACK.toml it runs
  std::string status = "pending";   // pending | running | finished | failed
  std::int64_t attempts = 0;        // ends that counted against it (a crash, a kill)
  std::int64_t exit_code = 0;       // of its last process (128 + signal when killed)
  std::string error, worker;
  std::int64_t cycles_done = 0, cycles_planned = 0;
  double wall_s = 0.0;              // summed over its processes
};

// A run's curves as `fit --db` reads them.
struct StoredRun {
  RunRecord run;
  std::vector<double> cycle, settlement_mm, broken_bond_fraction;  // NaN where NULL
};

class ResultsDb {
 public:
  // Opens (creating it if missing) for writing, upgrading an older schema in place in one
  // transaction. Throws std::runtime_error naming the file: not a database, a newer schema, a
  // contract table that lacks a contract column.
  static ResultsDb open(const std::string& path);
  // Opens an existing database read-only (any version up to kSchemaVersion, 0 included).
  static ResultsDb open_read(const std::string& path);
  ResultsDb(ResultsDb&&) noexcept;
  ResultsDb& operator=(ResultsDb&&) noexcept;
  ResultsDb(const ResultsDb&) = delete;
  ResultsDb& operator=(const ResultsDb&) = delete;
  ~ResultsDb();

  int schema_version() const;
  const std::string& path() const { return path_; }

  std::optional<RunRecord> find_run(const std::string& run_id) const;
  // Inserts the run, or, for a run of that id already present (a resumed run), updates its row.
  void put_run(const RunRecord& r);
  void set_status(const std::string& run_id, const std::string& status, std::int64_t cycles_done, double wall_s,
                  const std::string& error = "");
  // Rows are keyed by (run_id, cycle): writing a cycle again replaces it (a resume rewrites the
  // cycles after its checkpoint). One transaction per call.
  void put_cycles(const std::string& run_id, const std::vector<CycleRecord>& rows);
  void put_hysteresis(const std::string& run_id, const std::vector<HysteresisSample>& rows);
  void put_stage(const std::string& run_id, const StageRecord& s);
  void put_snapshot(const std::string& run_id, const SnapshotRecord& s);
  // Removes what a run wrote after `cycle` (cycles, hysteresis, snapshots): a resume from a
  // checkpoint at that cycle writes them again. Hysteresis samples are written within a cycle:
  // with `hysteresis_time_s`, those of later cycles are removed only after that time (a
  // checkpoint inside cycle + 1 keeps the samples taken before it).
  void truncate_after(const std::string& run_id, std::int64_t cycle, double hysteresis_time_s = -1e300);

  // Runs (all, or those named) with their curves, ordered by run_id; an unknown name throws.
  std::vector<StoredRun> read_runs(const std::vector<std::string>& only = {}) const;
  std::vector<CycleRecord> read_cycles(const std::string& run_id) const;

  // Campaigns (schema 2).
  std::optional<CampaignRecord> find_campaign(const std::string& name) const;
  std::vector<std::string> campaign_names() const;  // in the order they began
  void put_campaign(const CampaignRecord& c);
  // A new campaign and its tasks, in one transaction.
  void create_campaign(const CampaignRecord& c, const std::vector<TaskRecord>& tasks);
  void set_campaign_status(const std::string& name, const std::string& status);
  // Tasks are keyed by (campaign, task_id): writing one again replaces it. One transaction.
  void put_tasks(const std::vector<TaskRecord>& tasks);
  std::vector<TaskRecord> read_tasks(const std::string& campaign) const;
  // A task's row and, when `case_db` names a database that holds run `t.run_id` (the case's own
  // results, written by `sim`), that run's rows (runs, cycles, hysteresis, stages, snapshots)
  // copied in place of any this database held for it: all in one transaction, so the campaign
  // database never holds a half-copied run. `run_status`, when not empty, overrides the copied
  // run's status and error (a case that failed twice: "error").
  void end_task(const TaskRecord& t, const std::string& case_db, const std::string& run_status = "");

 private:
  ResultsDb(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  void exec(const std::string& sql) const;
  void migrate();
  sqlite3* db_ = nullptr;
  std::string path_;
};

// ISO-8601 UTC time now ("2026-12-17T13:20:00Z").
std::string utc_now();

}  // namespace ts::results
