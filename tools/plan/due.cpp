// `due`: the segments whose chosen curve reaches the limit within the horizon, ranked by the
// P50 date (a date of -1, beyond the runtime's horizon, ranks last).
#include <algorithm>

#include "commands.hpp"
#include "timefmt.hpp"

namespace ts::plan {
namespace {

std::int64_t rank_key(std::int64_t d) { return d < 0 ? INT64_MAX : d; }

void add_date(planning::Table& t, std::int64_t d) {
  if (d < 0) t.add_empty();
  else t.add(planning::iso_utc(d));
}

}  // namespace

void run_due(Context& c, const DueArgs& a, std::ostream& out) {
  const double within_s = duration_arg("--within", a.within);
  if (a.limit_mm < 0.0) throw UsageError("--limit-mm: must be > 0");
  c.open();
  const auto f = c.forecaster();
  const std::vector<planning::PlanSegment> segs = c.db->segments({a.line, "", true});
  const int band = band_of(a.by);
  const std::int64_t until = c.now + static_cast<std::int64_t>(within_s * 1e6);
  struct Row {
    std::size_t i;
    planning::Dates d;
  };
  std::vector<Row> rows;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const planning::Dates d = f->limit_dates(segs[i], {}, a.limit_mm);
    if (d.by(band) >= 0 && d.by(band) <= until) rows.push_back({i, d});
  }
  std::sort(rows.begin(), rows.end(), [&](const Row& x, const Row& y) {
    const auto kx = rank_key(x.d.p50), ky = rank_key(y.d.p50);
    return kx != ky ? kx < ky : segs[x.i].id < segs[y.i].id;
  });
  const auto cals = c.db->calibrations();
  planning::Table t({{"rank", 0}, {"segment_id"}, {"line"}, {"from_m", 5}, {"to_m", 5}, {"settlement_mm", 3},
                     {"limit_mm", 3}, {"date_p10"}, {"date_p50"}, {"date_p90"}, {"days_p50", 3},
                     {"mgt_per_year", 3}, {"axles_per_day", 3}, {"calibration"}});
  t.reserve(rows.size());
  int rank = 0;
  for (const Row& r : rows) {
    const planning::PlanSegment& s = segs[r.i];
    const runtime::Calibration& cal = f->calibration(s);
    const auto it = cals.find(cal.id);
    t.row().add_int(++rank).add(s.id).add(s.line).add(s.from_m).add(s.to_m).add(s.settlement_mm[1]);
    t.add(a.limit_mm > 0.0 ? a.limit_mm : s.limit_mm);
    add_date(t, r.d.p10);
    add_date(t, r.d.p50);
    add_date(t, r.d.p90);
    if (r.d.p50 >= 0) t.add(1e-6 * static_cast<double>(r.d.p50 - c.now) / planning::kDay_s);
    else t.add_empty();
    t.add(planning::mgt_per_year(s, f->settings(), cal.load_exponent)).add(planning::axles_per_day(s, f->settings()));
    t.add(std::to_string(cal.id) + " " + (it == cals.end() ? std::string() : it->second.law));
  }
  t.write(out, c.format);
}

}  // namespace ts::plan
