#include "schedule.hpp"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "timefmt.hpp"

namespace ts::planning {
namespace {

constexpr std::int64_t kWeek_us = 7LL * 86400LL * 1000000LL;

struct SimState {  // one segment in the simulation
  std::int64_t since = 0;           // time of the state below
  std::array<double, 3> from{};     // the runtime state then (PlanSegment::state_mm)
  std::int64_t deadline = -1;       // -1: none in the horizon
  double life_s = std::numeric_limits<double>::infinity();  // from a fresh tamping
  int visited_week = -1;
};

class Planner {
 public:
  Planner(const std::vector<PlanSegment>& segs, const Forecaster& f, const ScheduleOptions& o)
      : segs_(segs), f_(f), o_(o), st_(segs.size()) {
    end_ = o.start_utime + static_cast<std::int64_t>(o.horizon_s * 1e6);
    double shortest = o.possession_m;
    for (const PlanSegment& p : segs) {
      if (p.to_m - p.from_m > 0.0) shortest = std::min(shortest, p.to_m - p.from_m);
    }
    cap_ = static_cast<long long>(o.crews) * o.per_week * (1 + static_cast<long long>(o.possession_m / shortest));
    for (std::size_t i = 0; i < segs.size(); ++i) {
      SimState& s = st_[i];
      s.since = segs[i].last_utime;
      s.from = segs[i].state_mm;
      const Dates fresh = f.limit_dates_after_tamping(segs[i], 0, o.traffic);
      if (fresh.by(o.band) >= 0) s.life_s = 1e-6 * static_cast<double>(fresh.by(o.band));
      set_deadline(i, f.limit_dates(segs[i], o.traffic).by(o.band));
    }
  }

  Schedule run() {
    Schedule out;
    out.capacity = o_.crews * o_.per_week;
    out.weeks = static_cast<int>(std::ceil(o_.horizon_s / (7.0 * 86400.0)));
    for (int w = 0; w < out.weeks; ++w) week(w, out);
    for (const auto& [d, i] : due_) {
      Missed m;
      m.segment = i;
      m.deadline_utime = d;
      m.settlement_mm = f_.settlement_at(segs_[i], end_, o_.traffic, st_[i].since, st_[i].from);
      out.missed.push_back(m);
    }
    return out;
  }

 private:
  const std::vector<PlanSegment>& segs_;
  const Forecaster& f_;
  const ScheduleOptions& o_;
  std::vector<SimState> st_;
  std::set<std::pair<std::int64_t, std::size_t>> due_;  // deadlines inside the horizon
  std::int64_t end_ = 0;
  int possession_ = 0;
  long long cap_ = 1;  // segments a week's possessions can cover at most

  void set_deadline(std::size_t i, std::int64_t d) {
    st_[i].deadline = d >= 0 && d < end_ ? d : -1;
    if (st_[i].deadline >= 0) due_.insert({st_[i].deadline, i});
  }

  // Segments still keepable (deadline not passed) that must be done this week so the later
  // deadlines stay feasible.
  std::size_t needed_now(std::int64_t t, int capacity) const {
    long long x = 0, k = 0;
    const long long n = static_cast<long long>(due_.size());
    for (auto it = due_.lower_bound({t, 0}); it != due_.end(); ++it) {
      ++k;
      const long long j = (it->first - t) / kWeek_us;
      if (n - j * capacity <= x) break;  // later deadlines cannot need more
      x = std::max(x, k - j * capacity);
      if (x >= cap_) break;  // more than the week's possessions can cover anyway
    }
    return static_cast<std::size_t>(x);
  }

  bool joins(std::size_t j, std::int64_t t, int w) const {
    const SimState& s = st_[j];
    if (s.deadline < 0 || s.visited_week == w) return false;
    if (s.deadline < t + kWeek_us) return true;  // due this week anyway
    if (!std::isfinite(s.life_s)) return false;
    const double now_visits = std::floor(1e-6 * static_cast<double>(end_ - t) / s.life_s);
    const double later_visits = 1.0 + std::floor(1e-6 * static_cast<double>(end_ - s.deadline) / s.life_s);
    return now_visits < later_visits;
  }

  bool neighbours(std::size_t a, std::size_t b) const { return segs_[a].line == segs_[b].line; }

  std::vector<std::size_t> possession(std::size_t i, std::int64_t t, int w) const {
    double lo = segs_[i].from_m, hi = segs_[i].to_m;
    std::size_t first = i, last = i;
    auto fits = [&](std::size_t j) {
      const double l = std::min(lo, segs_[j].from_m), h = std::max(hi, segs_[j].to_m);
      if (h - l > o_.possession_m) return false;
      lo = l;
      hi = h;
      return true;
    };
    // Grow towards the earlier-due side first, one neighbour at a time.
    bool grew = true;
    while (grew) {
      grew = false;
      if (first > 0 && neighbours(first - 1, i) && joins(first - 1, t, w) && fits(first - 1)) {
        --first;
        grew = true;
      }
      if (last + 1 < segs_.size() && neighbours(last + 1, i) && joins(last + 1, t, w) && fits(last + 1)) {
        ++last;
        grew = true;
      }
    }
    std::vector<std::size_t> out;
    for (std::size_t j = first; j <= last; ++j) out.push_back(j);
    return out;
  }

  void visit(std::size_t i, std::int64_t t, int w, int crew, bool grouped, Schedule& out) {
    SimState& s = st_[i];
    Visit v;
    v.utime = t;
    v.week = w;
    v.crew = crew;
    v.possession = possession_;
    v.segment = i;
    v.settlement_mm = f_.settlement_at(segs_[i], t, o_.traffic, s.since, s.from);
    v.deadline_utime = s.deadline;
    v.kept = s.deadline < 0 || t <= s.deadline;
    v.grouped = grouped;
    if (!v.kept) out.missed.push_back({i, s.deadline, t, v.settlement_mm});
    out.visits.push_back(v);
    if (s.deadline >= 0) due_.erase({s.deadline, i});
    s.since = t;
    s.from = {0.0, 0.0, 0.0};
    s.visited_week = w;
    s.deadline = -1;
  }

  // The next possession's segment: the earliest keepable deadline while keepable ones are
  // needed, then the earliest passed one (already over the limit: tamped when capacity allows,
  // never at the cost of a deadline that can still be kept).
  std::size_t primary(std::int64_t t, int w, bool keepable) const {
    auto it = keepable ? due_.lower_bound({t, 0}) : due_.begin();
    for (; it != due_.end() && (keepable || it->first < t); ++it) {
      if (st_[it->second].visited_week != w) return it->second;
    }
    return SIZE_MAX;
  }

  void week(int w, Schedule& out) {
    const std::int64_t t = o_.start_utime + w * kWeek_us;
    const std::size_t need = needed_now(t, out.capacity);
    std::size_t covered = 0;
    std::vector<std::size_t> done;
    for (int p = 0; p < out.capacity; ++p) {
      std::size_t i = covered < need ? primary(t, w, true) : SIZE_MAX;
      if (i == SIZE_MAX) i = primary(t, w, false);
      if (i == SIZE_MAX) break;
      const int crew = 1 + p % o_.crews;
      for (std::size_t j : possession(i, t, w)) {
        const bool grouped = j != i && st_[j].deadline >= t + kWeek_us;
        if (st_[j].deadline >= t) ++covered;
        visit(j, t, w, crew, grouped, out);
        done.push_back(j);
      }
      ++possession_;
      ++out.possessions;
    }
    // Deadlines after this week's tampings (a segment is visited at most once a week).
    for (std::size_t j : done) {
      if (std::isfinite(st_[j].life_s)) set_deadline(j, t + static_cast<std::int64_t>(st_[j].life_s * 1e6));
    }
  }
};

}  // namespace

Schedule plan_tamping(const std::vector<PlanSegment>& segments, const Forecaster& f, const ScheduleOptions& o) {
  return Planner(segments, f, o).run();
}

}  // namespace ts::planning
