// The line report: one self-contained HTML page (inline CSS and SVG, no scripts, no network
// resources) a person opens in a browser. Sections: per line, settlement along the chainage
// (P50 with its P10-P90 band) against the warning and intervention limits; the due list; the
// forecast of each of the earliest-due segments with its band; every segment's state and
// traffic; measured settlement beside the forecast; recent maintenance; the calibration's provenance. Numbers to 3 significant digits.
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "forecast.hpp"
#include "line_db.hpp"

namespace ts::report {

struct ReportInput {
  std::string db_path;
  std::int64_t now = 0;                  // planning time (the state's newest count)
  double within_s = 180.0 * 86400.0;     // due list horizon
  double forecast_s = 365.25 * 86400.0;  // forecast charts' span
  int max_forecasts = 12;                // forecast charts for the earliest-due segments
  std::vector<planning::PlanSegment> segments;
  std::map<std::int64_t, planning::CalibrationInfo> calibrations;
  std::vector<planning::Maintenance> maintenance;  // newest first
  std::vector<planning::MeasuredPoint> measurements;  // by segment, oldest first
};

void write_report(const ReportInput& in, const planning::Forecaster& f, std::ostream& out);

}  // namespace ts::report
