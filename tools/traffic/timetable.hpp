// Realistic traffic for tracksettle-traffic: train types from a TOML timetable (default: heavy
// haul, loaded 30 t and empty 5 t axles) running over a line of segments, each counted by a
// wayside station, or a recorded timetable CSV replayed. Produces the load counts a wayside axle
// counter publishes: per (station, segment) cumulative axles per load bin since the station's
// boot, with occasional counter restarts (new boot_id, counts from zero). Deterministic for a
// seed: trains arrive as a Poisson process per type (std::mt19937_64).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ts::traffic {

struct TrainType {
  std::string name;
  double axle_t = 30.0;       // tonnes per axle
  int axles = 208;            // axles per train
  double per_day = 10.0;      // mean trains a day
  double speed_kmh = 60.0;
};

struct Timetable {
  std::vector<TrainType> trains;
  int segments = 20;                 // seg-0 ... (prefix + index)
  std::string segment_prefix = "seg-";
  double segment_m = 200.0;          // a train reaches segment k after k segment_m / speed
  int segments_per_station = 1;      // station src-j counts segments j*n ... j*n + n - 1
  std::string station_prefix = "src-";
  double restarts_per_year = 0.0;    // per station: counter restarts (Poisson)
  std::uint64_t seed = 1;
};

// The built-in heavy-haul line: 20 segments of 200 m; 12 loaded trains a day (52 wagons of 4
// axles at 30 t, 60 km/h) and 12 empty ones back (5 t axles, 80 km/h).
Timetable heavy_haul();
// Reads a timetable TOML (format in tools/README.md). Throws std::runtime_error "FILE: key: why".
Timetable load_timetable(const std::string& file);

// One wayside message: the station's cumulative counts for one segment.
struct Count {
  std::int64_t utime = 0;
  std::string station, segment;
  std::int64_t boot_id = 1, seq = 0;
  std::vector<float> axle_load_t;          // bin centres, ascending
  std::vector<std::int64_t> axles;         // cumulative since boot
  float speed_kmh = 0.0f;
};

// Calls `emit` for every count from start_utime for duration_s of traffic, in time order.
// The same Count object is reused between calls (no allocation per message once warm).
void run_timetable(const Timetable& tt, std::int64_t start_utime, double duration_s,
                   const std::function<void(const Count&)>& emit);

// Replays a recorded timetable CSV: header `time,station,segment,<load t>,<load t>,...`, a row per
// passage with the axles of each load bin in that passage (time ISO 8601 UTC or utime in us).
// Counts accumulate per (station, segment). Rows must be in time order. Throws
// std::runtime_error "FILE:LINE: why".
void replay_csv(const std::string& file, const std::function<void(const Count&)>& emit);

}  // namespace ts::traffic
