// Where the data are: the ranges of the conditions a calibration was fitted on (cyclic deviator
// q, confinement sigma3', stress ratio q/sigma3', frequency) and the load hull, the convex hull
// of the conditions' (ln sigma3', ln q) points. A reference (or any condition) outside them is
// an extrapolation of the condition factors: the calibrator reports it in the summary, report
// and record, and `--store` refuses it unless asked explicitly (--allow-extrapolation).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "calibrate/data.hpp"

namespace ts::calibrate {

struct Range {
  double lo = 0.0, hi = 0.0;
  bool contains(double v) const;  // inside [lo, hi] to a relative 1e-9 (levels written in the data)
};

struct DataHull {
  Range deviator_kpa, confining_kpa, stress_ratio, frequency_hz;
  std::vector<std::array<double, 2>> load;  // hull vertices (ln sigma3', ln q), counter-clockwise
  bool empty = true;
  // Why (q, s3, f) lies outside the data, one line per reason naming the data's range; empty
  // when it lies inside. A condition not given (NaN) is not checked.
  std::vector<std::string> outside(double q_kpa, double s3_kpa, double f_hz) const;
  std::string describe() const;  // "q 230-370 kPa, s3' 10-60 kPa, q/s3' 3.83-23, f 5-60 Hz"
};

// The hull of the conditions of `data` (series without a condition are skipped).
DataHull data_hull(const std::vector<Series>& data);

}  // namespace ts::calibrate
