// Shared by the runtime's tests: a log-law calibration, an engine with two segments, load
// counts as publishers send them, and fresh databases.
#pragma once

#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "decode.hpp"
#include "engine.hpp"
#include "store.hpp"
#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"

namespace ts::runtime::test {

inline Calibration log_calibration(double exponent = 1.0) {
  Calibration c;
  c.id = 7;
  c.settlement[0] = {ts::laws::Family::Log, {1.5, 1.2, 0.0}};
  c.settlement[1] = {ts::laws::Family::Log, {2.0, 1.5, 0.0}};
  c.settlement[2] = {ts::laws::Family::Log, {2.5, 1.8, 0.0}};
  c.has_breakage = true;
  c.breakage = {ts::laws::Family::BreakageHyperbolic, {0.1, 1e4, 0.0}};
  c.load_exponent = exponent;
  return c;
}

inline Engine make_engine(double exponent = 1.0) {
  Engine e(log_calibration(exponent), Settings{});
  Segment s;
  s.id = "seg-0";
  s.warning_mm = 20.0;
  s.limit_mm = 30.0;
  e.add_segment(s);
  s.id = "seg-1";
  e.add_segment(s);
  return e;
}

inline tracksettle::load_count_t message(const char* seg, std::int64_t seq, std::vector<std::int64_t> counts,
                                  std::int64_t boot = 1, std::vector<float> loads = {20.0f, 30.0f, 36.0f}) {
  tracksettle::load_count_t m;
  m.utime = 1767225600000000LL + seq * 3600000000LL;
  m.source_id = "src-a";
  m.boot_id = boot;
  m.seq = seq;
  m.segment_id = seg;
  m.n_bins = static_cast<std::int32_t>(loads.size());
  m.axle_load_t = loads;
  m.axles_cumulative = counts;
  m.speed_kmh = 80.0f;
  return m;
}

inline std::vector<unsigned char> encode(const tracksettle::load_count_t& m) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

// A new runtime database in the temporary directory: a log-law calibration (id 1, exponent 1)
// and segments seg-0 .. seg-(n-1) with 20/30 mm limits.
inline std::string fresh_db(const char* name, int n_segments) {
  const std::string db = (std::filesystem::temp_directory_path() / name).string();
  std::filesystem::remove(db);
  Store st(db);
  st.exec("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
          "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 1.0)");
  for (int k = 0; k < n_segments; ++k)
    st.exec("INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-" + std::to_string(k) + "', 'L', 20, 30)");
  return db;
}

inline Outcome feed(Engine& e, const tracksettle::load_count_t& m) {
  const auto buf = encode(m);
  LoadCount lc;
  REQUIRE(decode_load_count(buf.data(), buf.size(), lc));
  return e.apply(lc, 0.0);
}

// The same, received at wall-clock time now_s (staleness).
inline Outcome feed_at(Engine& e, const tracksettle::load_count_t& m, double now_s) {
  const auto buf = encode(m);
  LoadCount lc;
  REQUIRE(decode_load_count(buf.data(), buf.size(), lc));
  return e.apply(lc, now_s);
}

}  // namespace ts::runtime::test
