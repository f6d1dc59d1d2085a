// Forecasts from the stored state with the runtime's own rules: time to the limit is
// ts::runtime::Engine::predict (remaining cycles on each calibrated curve at the current traffic
// rate and load factor) and future settlement is Engine::harden (strain hardening, runtime/README.md),
// so a planner's date is the date the daemon publishes.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>

#include "engine.hpp"
#include "line_db.hpp"

namespace ts::planning {

// The traffic a forecast assumes: the stored moving averages, or a what-if's changes to them.
struct Traffic {
  double rate_factor = 1.0;   // multiplies the cycle rate (--traffic-factor)
  double load_ratio = 1.0;    // multiplies every axle load (dynamic or static); F scales by ratio^n
  double heavy_axle_t = 0.0;  // > 0: the loaded axles (bins above half the heaviest) become this
};

struct Dates {  // when each curve reaches the limit; -1 beyond the runtime's horizon (never)
  std::int64_t p10 = -1, p50 = -1, p90 = -1;
  std::int64_t by(int band) const { return band == 0 ? p10 : band == 1 ? p50 : p90; }
};

class Forecaster {
 public:
  // calibrations: all of the database's (a segment uses the one its state was computed with;
  // a segment without state the newest).
  Forecaster(const std::map<std::int64_t, CalibrationInfo>& calibrations, const runtime::Settings& settings);

  const runtime::Calibration& calibration(const PlanSegment& s) const;
  // Load factor F the segment's traffic would have under `t` (stored mean F when unchanged).
  double load_factor(const PlanSegment& s, const Traffic& t) const;
  // Dates the segment reaches limit_mm (its own limit when <= 0) under traffic `t`.
  Dates limit_dates(const PlanSegment& s, const Traffic& t, double limit_mm = 0.0) const;
  // The same for a segment tamped at `since` (settlement 0 then, same traffic).
  Dates limit_dates_after_tamping(const PlanSegment& s, std::int64_t since, const Traffic& t) const;
  // P10/P50/P90 settlement at `when` (>= the state's time) if traffic goes on as `t`;
  // `since`/`from` give the state to start from (default: the stored one; `from` is the
  // runtime's state, PlanSegment::state_mm, which a measured segment's posterior scales).
  std::array<double, 3> settlement_at(const PlanSegment& s, std::int64_t when, const Traffic& t) const;
  std::array<double, 3> settlement_at(const PlanSegment& s, std::int64_t when, const Traffic& t, std::int64_t since,
                                      const std::array<double, 3>& from) const;
  const runtime::Settings& settings() const { return settings_; }

 private:
  std::map<std::int64_t, std::unique_ptr<runtime::Engine>> engines_;
  runtime::Settings settings_;
  const runtime::Engine& engine(const PlanSegment& s) const;
  Dates dates(const runtime::Engine& e, runtime::Segment& scratch) const;
};

// Traffic figures for people: axles per day from the cycle rate, mean axle load from the counted
// bins (or, without bins, the load that gives the stored factor), MGT per year from both.
double axles_per_day(const PlanSegment& s, const runtime::Settings& set);
double mean_axle_t(const PlanSegment& s, const runtime::Settings& set, double load_exponent);
double mgt_per_year(const PlanSegment& s, const runtime::Settings& set, double load_exponent);

// Dynamic amplification of the wheel load with speed (Eisenmann, in Esveld, Modern Railway
// Track, 2nd ed. 2001, sec. 2.3): phi = 1 + t delta eta, eta = 1 (V <= 60 km/h),
// 1 + (V - 60)/140 (60 < V <= 200); t = 3 (99.7 % of loads), delta = 0.2 (track in good condition).
double dynamic_factor(double speed_kmh);

}  // namespace ts::planning
