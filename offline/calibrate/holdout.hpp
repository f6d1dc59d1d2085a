// Held-out checks of the condition factors: each condition left out in turn, and each stress
// level ((sigma3', q) pair, all its frequencies) left out in turn; the joint fit on the rest
// predicts what was left out. Error = |predicted - measured| / measured at the held-out curve's
// last N; baseline = one pooled curve fitted to the rest with no factors (G = 1). Run for both
// factor families (power, stress-ratio) with one law family.
#pragma once

#include <string>
#include <vector>

#include "calibrate/data.hpp"
#include "calibrate/fit.hpp"

namespace ts::calibrate {

struct HoldoutRow {
  std::string mode;     // "condition" or "stress level"
  std::string factors;  // "power" or "stress-ratio"
  std::string label;    // the held-out series
  double measured = 0.0, predicted = 0.0, pooled = 0.0;  // at its last N (mm); +inf: beyond failure
  double error = 0.0, pooled_error = 0.0;                // relative to measured
};

struct HoldoutSummary {
  std::string mode, factors;
  int series = 0;
  double median_error = 0.0, median_pooled_error = 0.0;
  std::string note;  // folds the family could not fit (e.g. too few q/s3' levels left)
};

struct Holdout {
  std::vector<HoldoutRow> rows;
  std::vector<HoldoutSummary> summary;
};

// `opt.family` is the law; the global stage of `opt` is used for every fold.
Holdout holdout(const std::vector<Series>& data, const FitOptions& opt);

}  // namespace ts::calibrate
