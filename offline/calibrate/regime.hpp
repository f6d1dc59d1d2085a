// The regime of one cyclic test, after Sun, Indraratna & Nimbalkar (2016, JGGE 142(1)), who
// found three with rising frequency: plastic shakedown (the permanent strain stops growing),
// ratcheting (it keeps growing at a steady rate per log-cycle) and plastic collapse (it runs to
// failure). Criterion, on the curve as given (strain = value / layer thickness):
//   collapse   the strain reaches the failure cut-off anywhere in the test (default 0.29: the
//              digitised data's 0.30 failure line less their reading error of 2 % of the
//              0.35 full scale, calibration_data/README.md);
//   shakedown  otherwise, when the strain gained over the last log-cycle of the test
//              (eps(N_end) - eps(N_end/10), linear in ln N between points) is below
//              `shakedown_rate` (default 5 %) of the strain at N_end;
//   ratcheting otherwise.
// Collapsed series are failure, not settlement: the calibrator leaves them out of the law by
// default, and reports the collapse boundary of the data (per confinement and load, the
// frequency bracket between the fastest test that did not collapse and the slowest that did).
#pragma once

#include <string>
#include <vector>

#include "calibrate/data.hpp"

namespace ts::calibrate {

enum class Regime { Shakedown, Ratcheting, Collapse };
const char* regime_name(Regime r);  // "shakedown", "ratcheting", "collapse"

struct RegimeOptions {
  double thickness_mm = 300.0;   // strain = value_mm / thickness (the reader's strain -> mm)
  double failure_strain = 0.29;  // cut-off, see above
  double shakedown_rate = 0.05;  // strain per last log-cycle / final strain
};

struct Classified {
  Regime regime = Regime::Shakedown;
  double final_strain = 0.0;     // at the last N
  double max_strain = 0.0;
  double last_decade_gain = 0.0; // eps(N_end) - eps(N_end/10), as a fraction of final_strain
  double n_failure = 0.0;        // first N at or above the cut-off (collapse), else 0
};

// A settlement series (sorted by N) classified; a series spanning less than one log-cycle is
// judged on its whole span scaled to one log-cycle.
Classified classify(const Series& s, const RegimeOptions& opt);

// One line per (sigma3', q) group holding a collapsed test: the frequency bracket of the
// collapse boundary, e.g. "s3' = 10 kPa, q = 230 kPa (q/s3' = 23): collapse between 20 and
// 40 Hz (no collapse at <= 20 Hz; collapse at >= 40 Hz)". Groups without collapse say so.
std::vector<std::string> collapse_boundary(const std::vector<Series>& data, const std::vector<Classified>& cls);

}  // namespace ts::calibrate
