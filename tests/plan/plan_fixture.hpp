// A runtime database built in the test from known state: calibration log law (P10 a=1 b=1,
// P50 a=2 b=2, P90 a=3 b=3, load exponent 2), so every date and settlement has a closed form:
// s = a + b ln N (N >= 1), N(s) = exp((s - a) / b).
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "store.hpp"

namespace plan_test {

constexpr std::int64_t kT0 = 1798761600000000LL;  // 2027-01-01T00:00:00Z
constexpr double kDay = 86400.0;

inline double n_of(double s, double a, double b) { return s >= a ? std::exp((s - a) / b) : s / a; }

struct SegmentSpec {
  std::string id, line = "L1";
  double from_m = 0, to_m = 200, warning_mm = 8, limit_mm = 12;
  double s10 = 0, s50 = 0, s90 = 0, rate = 0, factor = 1;
  bool state = true;
};

inline std::string fresh_db(const std::string& name, const std::vector<SegmentSpec>& segs) {
  const std::string db = (std::filesystem::temp_directory_path() / name).string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(db + ext);
  ts::runtime::Store st(db);
  st.exec("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent, data) "
          "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1 b=1', 'a=2 b=2', 'a=3 b=3', 2.0, 'test data')");
  for (const auto& s : segs) {
    std::ostringstream q;
    q.precision(17);
    q << "INSERT INTO segments VALUES('" << s.id << "','" << s.line << "'," << s.from_m << "," << s.to_m << ","
      << s.warning_mm << "," << s.limit_mm << ")";
    st.exec(q.str());
    if (!s.state) continue;
    std::ostringstream r;
    r.precision(17);
    r << "INSERT INTO segment_state VALUES('" << s.id << "',1,1000," << n_of(s.s50, 2, 2) << "," << s.s10 << "," << s.s50
      << "," << s.s90 << ",0," << s.rate << "," << s.factor << ",1," << kT0 << ",0,0,0,-1,0,0,0,1,1,1,0)";
    // + schema v3: last_maintenance_kind, last_heard_unix_s; v4: measurements, their sums,
    // theta P10/P50/P90, last_measurement_utime (never measured)
    st.exec(r.str());
  }
  return db;
}

// Rate that takes curve (a, b) from s to limit L at factor 1 in `days`.
inline double rate_for(double s, double limit, double a, double b, double days) {
  return (n_of(limit, a, b) - n_of(s, a, b)) / (days * kDay);
}

// CSV output -> rows of fields (no quoting in these tests' fields).
inline std::vector<std::vector<std::string>> csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) break;
    std::vector<std::string> f;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

}  // namespace plan_test
