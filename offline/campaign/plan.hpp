// PLAN.toml of `tracksettle-offline campaign`: the cases of a calibration campaign over load
// cases, as a full grid or a seeded Latin hypercube over TRACK.toml keys, each design point run
// with every sample seed (offline/campaign/README.md).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace ts::campaign {

// A value a case gives to a TRACK.toml key: a number, an integer (the plan wrote integers), a
// string or a boolean (grid `values` only).
using Value = std::variant<double, std::int64_t, std::string, bool>;
std::string value_text(const Value& v);  // as TOML writes it

// One varied TRACK.toml key ("load.stress_max").
struct Parameter {
  std::string key;
  std::vector<Value> values;  // grid: the levels (from `values`, or `levels` between min and max)
  double min = 0.0, max = 0.0;
  bool integer = false;       // min and max were integers: values are rounded
  bool log_scale = false;     // levels / hypercube strata even in log(value)
  bool range = false;         // given by min and max (a hypercube needs it)
};

struct Case {
  std::string id;             // "c001": design point major, seed minor
  std::int64_t point = 0;     // design point, 0-based
  std::int64_t sample_seed = 0;  // 0: the base track's own sample (no `sample` in the plan)
  std::vector<Value> values;  // one per Plan::parameters
};

struct Plan {
  std::string file;           // the plan, for messages
  std::string name;           // the campaign's name: runs.campaign, fit --campaign NAME
  std::string track;          // base TRACK.toml (absolute or relative to the working directory)
  std::string sample;         // SAMPLE.toml prepared once per seed (empty: the track's own sample)
  std::vector<std::int64_t> seeds;  // sample seeds; each design point is run with each
  bool keep_samples = false;  // accept a sample that misses its targets (`sample --keep`)
  std::int64_t cycles = 0;    // per case (0: the track's load.cycles)
  std::string design = "lhs"; // "grid" | "lhs"
  std::int64_t points = 10;   // lhs: design points
  std::uint64_t seed = 1;     // lhs: seed of the hypercube
  int threads = 1;            // OpenMP threads per case
  std::int64_t checkpoint_every = 100;  // cycles, per case
  std::vector<Parameter> parameters;
  std::vector<Case> cases;    // expanded: points x seeds
  std::string text;           // the plan file's text (stored with the campaign)
};

// Reads and expands a plan. Throws io::InputError "PLAN: key = value: problem" (exit 2) for a
// plan that cannot be run: a missing track, an empty range, a key the campaign sets itself.
Plan load_plan(const std::string& file);

// The TRACK.toml of one case: the base track with the case's values, its run id, the campaign's
// name and the prepared sample of its seed (`sample_path`, as written: relative to the case's
// config file or absolute). Throws io::InputError naming the key when the base track has a
// non-table where a varied key needs a table.
std::string case_track_toml(const Plan& p, const Case& c, const std::string& sample_path);

// The case's run id in the results database: "NAME.c001".
std::string run_id(const Plan& p, const Case& c);

// The case's values as a JSON object {"load.stress_max": 230000, ...}.
std::string values_json(const Plan& p, const Case& c);

// Latin hypercube on [0, 1)^dims, seeded: point i's coordinate d lies in stratum perm_d(i) of
// `points` equal strata. Portable: mt19937_64 (fully specified by the standard) with the
// integer-to-[0, 1) map and the shuffle written out, so a seed gives the same design on every
// platform.
std::vector<std::vector<double>> latin_hypercube(std::int64_t points, std::size_t dims, std::uint64_t seed);

}  // namespace ts::campaign
