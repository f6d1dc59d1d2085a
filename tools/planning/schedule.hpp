// Tamping plan with a fixed capacity: `crews` crews, each doing `per_week` possessions a week,
// over a horizon. The algorithm (tools/plan/README.md):
//   week by week, from the planning time, each segment has a deadline (the date its chosen curve
//   reaches the limit). The week's number of segments that must be done now is the smallest x
//   that keeps the rest feasible: x = max_k (k - C j_k) over the deadlines not yet passed, in
//   order (k = 1, 2, ...), j_k the week of the k-th deadline counted from this one, C possessions
//   a week. Possessions are opened earliest deadline first until x segments are covered; capacity
//   left over goes to segments already past their deadline (earliest first), never at the cost
//   of a deadline that can still be kept.
//   A possession grows from its segment to the neighbours on the same line (consecutive in
//   chainage, the stretch at most `possession_m` long) that must be done this week anyway, or
//   whose tamping now saves a visit over the horizon: visits needed if tamped now,
//   floor((end - now) / L), fewer than if tamped at its deadline d, 1 + floor((end - d) / L),
//   L the life from a fresh tamping. A tamped segment starts again from zero settlement with the
//   same traffic. A visit after the deadline, or none before the horizon ends for a segment
//   whose deadline falls inside it, is reported as not kept.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "forecast.hpp"

namespace ts::planning {

struct ScheduleOptions {
  int crews = 1, per_week = 1;
  std::int64_t start_utime = 0;
  double horizon_s = 2.0 * 365.25 * 86400.0;
  int band = 0;              // deadline from the P10 date (0), P50 (1) or P90 (2)
  double possession_m = 1000.0;
  Traffic traffic;
};

struct Visit {
  std::int64_t utime = 0;
  int week = 0, crew = 0, possession = 0;  // possession: running number over the plan
  std::size_t segment = 0;                 // index into the segments given
  std::array<double, 3> settlement_mm{};   // P10/P50/P90 just before the tamping
  std::int64_t deadline_utime = -1;
  bool kept = true;
  bool grouped = false;  // joined a neighbour's possession ahead of its own deadline
};

struct Missed {
  std::size_t segment = 0;
  std::int64_t deadline_utime = -1;
  std::int64_t visit_utime = -1;  // -1: no visit in the horizon
  std::array<double, 3> settlement_mm{};  // at the visit, or at the horizon's end
};

struct Schedule {
  std::vector<Visit> visits;
  std::vector<Missed> missed;
  int possessions = 0, capacity = 0, weeks = 0;
};

Schedule plan_tamping(const std::vector<PlanSegment>& segments, const Forecaster& f, const ScheduleOptions& o);

}  // namespace ts::planning
