// `schedule`: a tamping plan for the capacity given (algorithm in tools/planning/schedule.hpp
// and tools/plan/README.md): the visits with the settlement at each, and what cannot be kept.
#include "commands.hpp"
#include "schedule.hpp"
#include "timefmt.hpp"

namespace ts::plan {

void run_schedule(Context& c, const ScheduleArgs& a, std::ostream& out) {
  if (a.crews < 1 || a.crews > 1000) throw UsageError("--crews: expected 1 to 1000 crews");
  if (a.per_week < 1 || a.per_week > 100) throw UsageError("--per-week: expected 1 to 100 possessions a crew a week");
  if (!(a.possession_m > 0.0)) throw UsageError("--possession-m: must be > 0");
  planning::ScheduleOptions o;
  o.crews = a.crews;
  o.per_week = a.per_week;
  o.horizon_s = duration_arg("--horizon", a.horizon);
  if (o.horizon_s < 7.0 * planning::kDay_s || o.horizon_s > 50.0 * planning::kYear_s) {
    throw UsageError("--horizon: expected 1w to 50y");
  }
  o.band = band_of(a.by);
  o.possession_m = a.possession_m;
  c.open();
  o.start_utime = c.now;
  const auto f = c.forecaster();
  const std::vector<planning::PlanSegment> segs = c.db->segments({a.line, "", true});
  const planning::Schedule plan = planning::plan_tamping(segs, *f, o);

  planning::Table v({{"week", 0}, {"date"}, {"crew", 0}, {"possession", 0}, {"line"}, {"segment_id"}, {"from_m", 5},
                     {"to_m", 5}, {"settlement_p10_mm", 3}, {"settlement_mm", 3}, {"settlement_p90_mm", 3},
                     {"limit_mm", 3}, {"deadline"}, {"grouped"}, {"kept"}});
  v.reserve(plan.visits.size());
  for (const planning::Visit& x : plan.visits) {
    const planning::PlanSegment& s = segs[x.segment];
    v.row().add_int(x.week).add(planning::iso_date(x.utime)).add_int(x.crew).add_int(x.possession).add(s.line).add(s.id);
    v.add(s.from_m).add(s.to_m).add(x.settlement_mm[0]).add(x.settlement_mm[1]).add(x.settlement_mm[2]).add(s.limit_mm);
    if (x.deadline_utime < 0) v.add_empty();
    else v.add(planning::iso_utc(x.deadline_utime));
    v.add(x.grouped ? "yes" : "no").add(x.kept ? "yes" : "no");
  }
  planning::Table m({{"segment_id"}, {"line"}, {"deadline"}, {"visit"}, {"settlement_mm", 3}, {"settlement_p90_mm", 3},
                     {"limit_mm", 3}});
  m.reserve(plan.missed.size());
  for (const planning::Missed& x : plan.missed) {
    const planning::PlanSegment& s = segs[x.segment];
    m.row().add(s.id).add(s.line).add(planning::iso_utc(x.deadline_utime));
    if (x.visit_utime < 0) m.add_empty();
    else m.add(planning::iso_date(x.visit_utime));
    m.add(x.settlement_mm[1]).add(x.settlement_mm[2]).add(s.limit_mm);
  }
  const int capacity = plan.capacity * plan.weeks;
  if (c.format == planning::Format::Json) {
    out << "{\"start\": " << planning::json_string(planning::iso_utc(o.start_utime)) << ", \"weeks\": " << plan.weeks
        << ", \"possessions\": " << plan.possessions << ", \"capacity\": " << capacity
        << ", \"feasible\": " << (plan.missed.empty() ? "true" : "false") << ",\n\"visits\": ";
    v.write_json_array(out);
    out << ",\n\"not_kept\": ";
    m.write_json_array(out);
    out << "}\n";
    return;
  }
  if (c.format == planning::Format::Csv) {
    v.write(out, c.format);
    out << "\n";
    m.write(out, c.format);
    return;
  }
  out << "tamping plan from " << planning::iso_date(o.start_utime) << ", " << plan.weeks << " weeks, " << a.crews
      << " crew(s) x " << a.per_week << " possession(s)/week: " << plan.possessions << " of " << capacity
      << " possessions used, " << plan.visits.size() << " segment visits; deadlines from the " << a.by << " date\n\n";
  v.write(out, c.format);
  if (plan.missed.empty()) {
    out << "\nevery segment is kept under its limit over the horizon\n";
  } else {
    out << "\nNOT kept under the limit with this capacity (" << plan.missed.size() << "):\n";
    m.write(out, c.format);
  }
}

}  // namespace ts::plan
