// `segment ID`: its stored state, maintenance history, measured settlement beside the forecast
// it was compared with, and the forecast (settlement on the three curves at +1, +3, +6 and +12
// months from the planning time, traffic going on as it is).
#include "commands.hpp"
#include "timefmt.hpp"

namespace ts::plan {

void run_segment(Context& c, const std::string& id, std::ostream& out) {
  c.open();
  const auto f = c.forecaster();
  const std::vector<planning::PlanSegment> segs = c.db->segments({"", id, true});
  if (segs.empty()) throw UsageError("segment: \"" + id + "\" is not in table `segments` of " + c.db_path);
  const planning::PlanSegment& s = segs.front();
  const runtime::Calibration& cal = f->calibration(s);
  const planning::Dates d = f->limit_dates(s, {});
  planning::Table state({{"name"}, {"value", 6}});
  auto kv = [&](const std::string& k, double v) { state.row().add(k).add(v); };
  auto kt = [&](const std::string& k, const std::string& v) {
    state.row().add(k);
    if (v.empty()) state.add_empty();
    else state.add(v);
  };
  kt("segment_id", s.id);
  kt("line", s.line);
  kv("chainage_from_m", s.from_m);
  kv("chainage_to_m", s.to_m);
  kv("warning_mm", s.warning_mm);
  kv("limit_mm", s.limit_mm);
  kt("state_utc", s.has_state ? planning::iso_utc(s.last_utime) : "");
  state.row().add("axles_total").add_int(s.axles_total);
  kv("settlement_p10_mm", s.settlement_mm[0]);
  kv("settlement_mm", s.settlement_mm[1]);
  kv("settlement_p90_mm", s.settlement_mm[2]);
  kv("equivalent_cycles", s.equivalent_cycles);
  kv("load_factor", s.mean_factor);
  kv("axles_per_day", planning::axles_per_day(s, f->settings()));
  kv("mean_axle_t", planning::mean_axle_t(s, f->settings(), cal.load_exponent));
  kv("mgt_per_year", planning::mgt_per_year(s, f->settings(), cal.load_exponent));
  kt("limit_date_p10", planning::iso_utc(d.p10));
  kt("limit_date_p50", planning::iso_utc(d.p50));
  kt("limit_date_p90", planning::iso_utc(d.p90));
  kt("last_maintenance_utc", s.last_maintenance_utime > 0 ? planning::iso_utc(s.last_maintenance_utime) : "");
  state.row().add("calibration_id").add_int(cal.id);
  // What the measurements taught: the settlement scale factor theta (1 = the calibration's P50).
  state.row().add("measurements").add_int(s.posterior.measurements);
  kv("theta_p10", s.posterior.theta[0]);
  kv("theta_p50", s.posterior.theta[1]);
  kv("theta_p90", s.posterior.theta[2]);
  kt("last_measurement_utc", s.last_measurement_utime > 0 ? planning::iso_utc(s.last_measurement_utime) : "");

  // Each measured point beside the forecast: the calibration's P50 at that time (what it was
  // compared with) and the posterior's P50 there now (theta_p50 times it). Points from before
  // the last tamping are listed too (their settlement was since reset).
  planning::Table measured({{"utc"}, {"kind"}, {"source_id"}, {"measured_mm", 3}, {"sigma_mm", 3},
                            {"forecast_mm", 3}, {"posterior_mm", 3}});
  for (const auto& m : c.db->measurements(s.id)) {
    measured.row().add(planning::iso_utc(m.utime)).add(m.kind).add(m.source_id).add(m.settlement_mm).add(m.sigma_mm);
    measured.add(m.forecast_mm).add(s.posterior.theta[1] * m.forecast_mm);
  }

  planning::Table maint({{"utc"}, {"kind"}});
  for (const auto& m : c.db->maintenance(s.id, 1000)) maint.row().add(planning::iso_utc(m.utime)).add(m.kind);

  planning::Table fc({{"months", 0}, {"utc"}, {"settlement_p10_mm", 3}, {"settlement_mm", 3}, {"settlement_p90_mm", 3},
                      {"over_limit"}});
  for (const int months : {1, 3, 6, 12}) {
    const std::int64_t when = c.now + static_cast<std::int64_t>(months * planning::kMonth_s * 1e6);
    const auto S = f->settlement_at(s, when, {});
    fc.row().add_int(months).add(planning::iso_utc(when)).add(S[0]).add(S[1]).add(S[2]);
    fc.add(S[1] >= s.limit_mm ? "p50" : S[2] >= s.limit_mm ? "p90" : "no");
  }
  if (c.format == planning::Format::Json) {
    out << "{\"state\": ";
    state.write_json_array(out);
    out << ",\n\"maintenance\": ";
    maint.write_json_array(out);
    out << ",\n\"measured\": ";
    measured.write_json_array(out);
    out << ",\n\"forecast\": ";
    fc.write_json_array(out);
    out << "}\n";
    return;
  }
  const bool table = c.format == planning::Format::Table;
  if (table) out << "state\n";
  state.write(out, c.format);
  out << (table ? "\nmaintenance\n" : "\n");
  maint.write(out, c.format);
  out << (table ? "\nmeasured settlement beside the forecast\n" : "\n");
  measured.write(out, c.format);
  out << (table ? "\nforecast (traffic as now)\n" : "\n");
  fc.write(out, c.format);
}

}  // namespace ts::plan
