// `whatif`: every segment's time to the limit under changed traffic, from the same laws and the
// same stored state (strain hardening: the settlement reached stays, the rest of the curve is
// run at the new load factor F' = F r^n and rate). Times are counted from the state's time
// (its newest count), so a traffic factor f gives exactly 1/f of the remaining time.
#include <algorithm>
#include <cmath>

#include "commands.hpp"
#include "timefmt.hpp"

namespace ts::plan {
namespace {

double years_from(std::int64_t date, std::int64_t t0) {
  return date < 0 ? NAN : 1e-6 * static_cast<double>(date - t0) / planning::kYear_s;
}

planning::Traffic traffic_of(const WhatifArgs& a) {
  planning::Traffic t;
  if (!(a.traffic_factor > 0.0) || !std::isfinite(a.traffic_factor)) throw UsageError("--traffic-factor: must be > 0");
  t.rate_factor = a.traffic_factor;
  if (!a.axle_load.empty()) {
    std::string v = a.axle_load;
    if (v.back() == 't') v.pop_back();
    char* end = nullptr;
    t.heavy_axle_t = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !(t.heavy_axle_t > 0.0) || t.heavy_axle_t > 80.0) {
      throw UsageError("--axle-load: \"" + a.axle_load + "\": expected tonnes per axle in (0, 80], e.g. 32t");
    }
  }
  if (a.speed_kmh != 0.0 || a.speed_now_kmh != 80.0) {
    if (!(a.speed_kmh > 0.0 && a.speed_kmh <= 200.0)) throw UsageError("--speed: expected km/h in (0, 200]");
    if (!(a.speed_now_kmh > 0.0 && a.speed_now_kmh <= 200.0)) throw UsageError("--speed-now: expected km/h in (0, 200]");
    t.load_ratio = planning::dynamic_factor(a.speed_kmh) / planning::dynamic_factor(a.speed_now_kmh);
  }
  return t;
}

}  // namespace

void run_whatif(Context& c, const WhatifArgs& a, std::ostream& out) {
  const planning::Traffic changed = traffic_of(a);
  c.open();
  const auto f = c.forecaster();
  const std::vector<planning::PlanSegment> segs = c.db->segments({a.line, "", true});
  const int band = band_of(a.by);
  struct Row {
    std::size_t i;
    std::int64_t now, then;
  };
  std::vector<Row> rows;
  rows.reserve(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    rows.push_back({i, f->limit_dates(segs[i], {}).by(band), f->limit_dates(segs[i], changed).by(band)});
  }
  std::sort(rows.begin(), rows.end(), [&](const Row& x, const Row& y) {
    const auto kx = x.then < 0 ? INT64_MAX : x.then, ky = y.then < 0 ? INT64_MAX : y.then;
    return kx != ky ? kx < ky : segs[x.i].id < segs[y.i].id;
  });
  planning::Table t({{"segment_id"}, {"line"}, {"limit_mm", 3}, {"load_factor", 4}, {"load_factor_whatif", 4},
                     {"date_" + a.by}, {"date_" + a.by + "_whatif"}, {"years", 3}, {"years_whatif", 3}, {"ratio", 4}});
  t.reserve(rows.size());
  for (const Row& r : rows) {
    const planning::PlanSegment& s = segs[r.i];
    const double y0 = years_from(r.now, s.last_utime), y1 = years_from(r.then, s.last_utime);
    t.row().add(s.id).add(s.line).add(s.limit_mm).add(s.mean_factor).add(f->load_factor(s, changed));
    if (r.now < 0) t.add_empty();
    else t.add(planning::iso_utc(r.now));
    if (r.then < 0) t.add_empty();
    else t.add(planning::iso_utc(r.then));
    t.add(y0).add(y1).add(y0 > 0.0 ? y1 / y0 : NAN);
  }
  t.write(out, c.format);
}

}  // namespace ts::plan
