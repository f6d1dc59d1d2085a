// Calibration data: curves of settlement (or breakage) against load cycles, one Series per test
// condition, read from calibration_data/ CSV files or from a results database of the coupled
// model. Values are held in the fitter's units: settlement in mm, breakage as a fraction.
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace ts::calibrate {

class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Kind { Settlement, Breakage };

struct Series {
  std::string label;     // condition, e.g. "Sun_et_al_2016 s3=10kPa q=230kPa f=10Hz axial_strain"
  std::string origin;    // file or database it came from
  std::string source;    // citation key or run id
  std::string quantity;  // as written: axial_strain, settlement_mm, breakage, bbi, ...
  Kind kind = Kind::Settlement;
  double deviator_kpa = std::numeric_limits<double>::quiet_NaN();   // cyclic q_max
  double confining_kpa = std::numeric_limits<double>::quiet_NaN();  // sigma_3'
  double frequency_hz = std::numeric_limits<double>::quiet_NaN();
  double vci_pct = 0.0;  // void contaminant index of the ballast (0 = fresh; empty in the file = 0)
  double weight = 1.0;
  std::vector<double> n, y;  // cycles and value (mm or fraction), sorted by n
};

struct ReadOptions {
  // Strain -> settlement: S = strain x thickness. Default: the seed paper's 300 mm ballast layer.
  double thickness_mm = 300.0;
  // Quantities kept (others are skipped and listed by the reader's caller).
  std::vector<std::string> quantities = {"axial_strain", "settlement_mm"};
};

// calibration_data CSV: header with at least source, confining_kPa, cyclic_deviator_max_kPa,
// frequency_Hz, quantity, cycles and one of value_fraction (strain, or breakage fraction) or
// value_mm; optional vci_pct, weight. Rows of one condition need not be contiguous or sorted.
// Throws DataError "FILE:LINE: column: problem".
std::vector<Series> read_csv(const std::string& path, const ReadOptions& opt);

// Results database of the coupled model (tracksettle-offline sim): tables
//   runs(run_id TEXT PRIMARY KEY, deviator_kpa REAL, confining_kpa REAL, frequency_hz REAL, ...)
//   cycles(run_id TEXT, cycle INTEGER, settlement_mm REAL, broken_bond_fraction REAL, ...)
// One settlement series (and one breakage series) per run; `runs` empty = all runs.
// `campaign`, when not empty: only the runs whose runs.campaign is that name.
std::vector<Series> read_results_db(const std::string& path, const std::vector<std::string>& runs,
                                    const std::string& campaign = "");

// The checks a series must pass before a fit with `n_params` parameters: finite values, N > 0,
// at least n_params + 1 distinct N, and for settlement and breakage (monotone laws) no drop of
// more than `monotone_tolerance` x (range of y) below the running maximum (digitised curves
// wobble by their reading error). Throws DataError naming the series.
void check_series(const Series& s, int n_params, double monotone_tolerance);

// Weights spread evenly in ln N within each series (trapezoid rule on the sorted ln N, so a
// curve sampled every cycle is not won by its last decade), each series summing to its
// `weight`, then all scaled so the weights sum to the number of points. Same layout as the
// concatenation of the series' points.
std::vector<double> log_n_weights(const std::vector<Series>& data);

}  // namespace ts::calibrate
