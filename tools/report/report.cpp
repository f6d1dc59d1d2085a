#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "svg.hpp"
#include "table.hpp"
#include "timefmt.hpp"

namespace ts::report {
namespace {

using planning::iso_date;
using planning::PlanSegment;
using planning::sig;

const char* kStyle = R"css(
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:0;color:#1d2733;background:#f4f6f9}
header{background:#1f3a5f;color:#fff;padding:18px 32px}
header h1{margin:0;font-size:22px;font-weight:600}
header p{margin:4px 0 0;opacity:.85;font-size:13px}
main{padding:8px 32px 40px;max-width:1280px}
section{background:#fff;border-radius:8px;box-shadow:0 1px 3px rgba(0,0,0,.08);padding:16px 20px;margin:16px 0}
h2{font-size:17px;margin:0 0 10px;color:#1f3a5f}
h3{font-size:14px;margin:14px 0 4px}
.kpis{display:flex;gap:14px;flex-wrap:wrap}
.kpi{background:#eef2f7;border-radius:6px;padding:8px 14px;min-width:120px}
.kpi b{display:block;font-size:20px}
.kpi span{font-size:12px;color:#52606d}
table{border-collapse:collapse;font-size:12.5px;width:100%}
.scroll{overflow-x:auto}
th,td{padding:4px 7px;border-bottom:1px solid #e4e8ee;text-align:left;white-space:nowrap}
th{background:#f0f3f7;font-weight:600}
td.n{text-align:right;font-variant-numeric:tabular-nums}
.st{display:inline-block;border-radius:9px;padding:0 8px;font-size:11.5px;color:#fff}
.s0{background:#3a8d5d}.s1{background:#d98b1a}.s2{background:#c0392b}.s3{background:#7f8c8d}
svg{display:block;max-width:100%;height:auto}
svg text{font-size:11px;fill:#3e4c59}
svg .title{font-size:12px;fill:#1d2733}
.grid line{stroke:#e6e9ee}
.axis line{stroke:#7b8794}
.band{fill:#8fb8e8;opacity:.55}
.p50{stroke:#1f4e8c;stroke-width:2;fill:none}
.warn{stroke:#d98b1a;stroke-width:1.5;stroke-dasharray:6 4;fill:none}
.limit{stroke:#c0392b;stroke-width:1.8;fill:none}
.now{stroke:#52606d;stroke-dasharray:2 3}
.measured{fill:#c0392b}
.sigma{stroke:#c0392b;stroke-width:1.2}
.calfc{stroke:#7b8794;stroke-width:1.5;stroke-dasharray:4 3;fill:none}
.legend text{font-size:11.5px}
.forecasts{display:grid;grid-template-columns:repeat(auto-fill,minmax(380px,1fr));gap:12px}
.note{font-size:12px;color:#52606d}
code{font-size:12px}
pre{font-size:11px;background:#f6f8fa;padding:8px;overflow:auto;max-height:260px}
)css";

std::string num(double v, int digits = 3) { return std::isfinite(v) ? sig(v, digits) : "-"; }
std::string date_or_dash(std::int64_t t) { return t < 0 ? "beyond horizon" : iso_date(t); }

int status(const PlanSegment& s) {
  if (s.limit_mm > 0 && s.settlement_mm[1] >= s.limit_mm) return 2;
  if (s.warning_mm > 0 && s.settlement_mm[1] >= s.warning_mm) return 1;
  return 0;
}
const char* status_name(int st) { return st == 2 ? "over limit" : st == 1 ? "warning" : "ok"; }

// "a=1.1509911817712317 b=0.2" -> "a=1.15 b=0.2": parameters for people.
std::string round_params(const std::string& text) {
  std::istringstream in(text);
  std::string tok, out;
  while (in >> tok) {
    const auto eq = tok.find('=');
    std::string shown = tok;
    if (eq != std::string::npos) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str() + eq + 1, &end);
      if (end && *end == '\0') shown = tok.substr(0, eq + 1) + sig(v, 4);
    }
    out += (out.empty() ? "" : " ") + shown;
  }
  return out;
}

void legend(std::ostream& o, double x, double y) {
  o << "<g class=\"legend\" transform=\"translate(" << x << "," << y << ")\">"
    << "<rect class=\"band\" x=\"0\" y=\"-8\" width=\"18\" height=\"10\"/><text x=\"24\" y=\"1\">P10-P90</text>"
    << "<line class=\"p50\" x1=\"86\" x2=\"104\" y1=\"-3\" y2=\"-3\"/><text x=\"110\" y=\"1\">P50</text>"
    << "<line class=\"warn\" x1=\"148\" x2=\"166\" y1=\"-3\" y2=\"-3\"/><text x=\"172\" y=\"1\">warning</text>"
    << "<line class=\"limit\" x1=\"230\" x2=\"248\" y1=\"-3\" y2=\"-3\"/><text x=\"254\" y=\"1\">limit</text></g>";
}

// Settlement along one line: per segment the band, the P50 and both limits as steps.
void line_chart(std::ostream& o, const std::string& line, const std::vector<const PlanSegment*>& segs) {
  double lo = segs.front()->from_m, hi = segs.front()->to_m, top = 0;
  for (const PlanSegment* s : segs) {
    lo = std::min(lo, s->from_m);
    hi = std::max(hi, std::max(s->to_m, s->from_m + 1.0));
    top = std::max({top, s->settlement_mm[2], s->limit_mm, s->warning_mm});
  }
  Frame f;
  f.top = 34;  // room for the legend above the plot
  const Scale x{lo, hi, f.x0(), f.x1()};
  const auto yt = nice_ticks(0, top * 1.08, 6);
  const Scale y{0, std::max(yt.back(), top * 1.08), f.y0(), f.y1()};
  o << "<svg class=\"line-chart\" viewBox=\"0 0 " << f.width << " " << f.height << "\" role=\"img\" data-line=\""
    << xml_escape(line) << "\" data-y0=\"" << y.p0 << "\" data-mm-per-px=\"" << 1.0 / -y.per_unit() << "\">";
  o << "<title>Settlement along line " << xml_escape(line) << "</title>";
  axes(o, f, x, y, nice_ticks(lo, hi, 8), yt, [](double v) { return sig(v / 1000.0, 3) + " km"; }, "chainage",
       "settlement (mm)");
  std::ostringstream band, p50, warn, limit;
  for (const PlanSegment* s : segs) {
    const double a = x(s->from_m), b = x(std::max(s->to_m, s->from_m + 1.0));
    band << "<rect class=\"band\" x=\"" << a << "\" width=\"" << std::max(0.5, b - a) << "\" y=\"" << y(s->settlement_mm[2])
         << "\" height=\"" << std::max(0.0, y(s->settlement_mm[0]) - y(s->settlement_mm[2])) << "\"/>";
    p50 << "<path class=\"p50\" data-segment=\"" << xml_escape(s->id) << "\" d=\"M" << a << " " << y(s->settlement_mm[1])
        << "H" << b << "\"><title>" << xml_escape(s->id) << ": " << num(s->settlement_mm[1]) << " mm (P10 "
        << num(s->settlement_mm[0]) << ", P90 " << num(s->settlement_mm[2]) << ")</title></path>";
    warn << (warn.tellp() ? "L" : "M") << a << " " << y(s->warning_mm) << "H" << b;
    limit << (limit.tellp() ? "L" : "M") << a << " " << y(s->limit_mm) << "H" << b;
  }
  o << band.str() << "<path class=\"warn\" d=\"" << warn.str() << "\"/><path class=\"limit\" d=\"" << limit.str() << "\"/>"
    << p50.str();
  legend(o, f.x1() - 300, 16);
  o << "</svg>\n";
}

// One segment's P10/P50/P90 settlement from now over `span_s`, traffic going on as it is.
void forecast_chart(std::ostream& o, const PlanSegment& s, const planning::Forecaster& fc, std::int64_t now,
                    double span_s) {
  constexpr int kPoints = 40;
  std::vector<std::array<double, 3>> v;
  double top = s.limit_mm;
  for (int k = 0; k <= kPoints; ++k) {
    const std::int64_t t = now + static_cast<std::int64_t>(span_s * 1e6 * k / kPoints);
    v.push_back(fc.settlement_at(s, t, {}));
    top = std::max(top, v.back()[2]);
  }
  Frame f{440, 220, 52, 26, 26, 38};
  const Scale x{0, span_s / planning::kMonth_s, f.x0(), f.x1()};
  const auto yt = nice_ticks(0, top * 1.08, 5);
  const Scale y{0, std::max(yt.back(), top * 1.08), f.y0(), f.y1()};
  o << "<svg class=\"forecast\" viewBox=\"0 0 " << f.width << " " << f.height << "\" data-segment=\"" << xml_escape(s.id)
    << "\"><title>Forecast for " << xml_escape(s.id) << "</title>";
  o << "<text x=\"" << f.x0() << "\" y=\"16\" class=\"title\">" << xml_escape(s.id) << " (" << xml_escape(s.line) << ", "
    << num(s.from_m / 1000.0) << "-" << num(s.to_m / 1000.0) << " km)</text>";
  axes(o, f, x, y, nice_ticks(0, span_s / planning::kMonth_s, 6), yt, [](double m) { return "+" + sig(m, 2) + " mo"; },
       "months from " + iso_date(now), "mm");
  const double step = span_s / planning::kMonth_s / kPoints;
  o << "<path class=\"band\" d=\"";
  for (int k = 0; k <= kPoints; ++k) o << (k ? "L" : "M") << x(k * step) << " " << y(v[static_cast<std::size_t>(k)][2]);
  for (int k = kPoints; k >= 0; --k) o << "L" << x(k * step) << " " << y(v[static_cast<std::size_t>(k)][0]);
  o << "Z\"/><path class=\"p50\" d=\"";
  for (int k = 0; k <= kPoints; ++k) o << (k ? "L" : "M") << x(k * step) << " " << y(v[static_cast<std::size_t>(k)][1]);
  o << "\"/><line class=\"warn\" x1=\"" << f.x0() << "\" x2=\"" << f.x1() << "\" y1=\"" << y(s.warning_mm) << "\" y2=\""
    << y(s.warning_mm) << "\"/><line class=\"limit\" x1=\"" << f.x0() << "\" x2=\"" << f.x1() << "\" y1=\""
    << y(s.limit_mm) << "\" y2=\"" << y(s.limit_mm) << "\"/></svg>\n";
}

struct Due {
  const PlanSegment* s;
  planning::Dates d;
};

std::vector<Due> due_list(const ReportInput& in, const planning::Forecaster& f) {
  std::vector<Due> out;
  const std::int64_t until = in.now + static_cast<std::int64_t>(in.within_s * 1e6);
  for (const PlanSegment& s : in.segments) {
    const planning::Dates d = f.limit_dates(s, {});
    if (d.p50 >= 0 && d.p50 <= until) out.push_back({&s, d});
  }
  std::sort(out.begin(), out.end(), [](const Due& a, const Due& b) {
    return a.d.p50 != b.d.p50 ? a.d.p50 < b.d.p50 : a.s->id < b.s->id;
  });
  return out;
}

void header(std::ostream& o, const ReportInput& in, const std::vector<Due>& due) {
  std::set<std::string> lines;
  int over = 0, warning = 0;
  for (const PlanSegment& s : in.segments) {
    lines.insert(s.line);
    over += status(s) == 2;
    warning += status(s) == 1;
  }
  o << "<header><h1>Track settlement report</h1><p>" << xml_escape(in.db_path) << " &middot; state as of "
    << planning::iso_utc(in.now) << " &middot; " << in.segments.size() << " segments on " << lines.size()
    << " line(s)</p></header><main>\n";
  o << "<section><div class=\"kpis\">"
    << "<div class=\"kpi\"><b>" << in.segments.size() << "</b><span>segments</span></div>"
    << "<div class=\"kpi\"><b>" << due.size() << "</b><span>due within " << sig(in.within_s / planning::kDay_s, 3)
    << " days (P50)</span></div>"
    << "<div class=\"kpi\"><b>" << over << "</b><span>at or over the limit</span></div>"
    << "<div class=\"kpi\"><b>" << warning << "</b><span>over the warning level</span></div></div>"
    << "<p class=\"note\">Forecasts assume the traffic continues at each segment's current rate and load "
       "(moving averages kept by the runtime); P10/P50/P90 are the calibration's bands, or for a measured segment "
       "the bands of its posterior.</p></section>\n";
}

void line_sections(std::ostream& o, const ReportInput& in) {
  std::map<std::string, std::vector<const PlanSegment*>> by_line;
  for (const PlanSegment& s : in.segments) by_line[s.line].push_back(&s);
  o << "<section><h2>Settlement along the line</h2>";
  for (const auto& [line, segs] : by_line) {
    o << "<h3>Line " << xml_escape(line.empty() ? "(unnamed)" : line) << "</h3>";
    line_chart(o, line, segs);
  }
  o << "</section>\n";
}

void due_section(std::ostream& o, const ReportInput& in, const std::vector<Due>& due, const planning::Forecaster& f) {
  o << "<section><h2>Due within " << sig(in.within_s / planning::kDay_s, 3) << " days</h2>";
  if (due.empty()) {
    o << "<p class=\"note\">No segment reaches its limit (P50) within the horizon.</p></section>\n";
    return;
  }
  o << "<table id=\"due\"><tr><th>#</th><th>segment</th><th>line</th><th>chainage (km)</th><th>settlement (mm)</th>"
       "<th>limit (mm)</th><th>P10 date</th><th>P50 date</th><th>P90 date</th><th>MGT/year</th><th>axles/day</th></tr>";
  int rank = 0;
  for (const Due& d : due) {
    const PlanSegment& s = *d.s;
    const double n = f.calibration(s).load_exponent;
    o << "<tr data-segment=\"" << xml_escape(s.id) << "\"><td class=\"n\">" << ++rank << "</td><td>" << xml_escape(s.id)
      << "</td><td>" << xml_escape(s.line) << "</td><td class=\"n\">" << num(s.from_m / 1000.0, 4) << "-"
      << num(s.to_m / 1000.0, 4) << "</td><td class=\"n\">" << num(s.settlement_mm[1]) << "</td><td class=\"n\">"
      << num(s.limit_mm) << "</td><td>" << date_or_dash(d.d.p10) << "</td><td>" << date_or_dash(d.d.p50) << "</td><td>"
      << date_or_dash(d.d.p90) << "</td><td class=\"n\">" << num(planning::mgt_per_year(s, f.settings(), n))
      << "</td><td class=\"n\">" << num(planning::axles_per_day(s, f.settings())) << "</td></tr>";
    if (rank >= 200) break;
  }
  o << "</table>";
  if (due.size() > 200) o << "<p class=\"note\">First 200 of " << due.size() << " shown (tracksettle-plan due lists all).</p>";
  o << "</section>\n";
}

void forecast_section(std::ostream& o, const ReportInput& in, const std::vector<Due>& due, const planning::Forecaster& f) {
  std::vector<const PlanSegment*> pick;
  for (const Due& d : due) pick.push_back(d.s);
  for (const PlanSegment& s : in.segments) {  // then the most settled, if few are due
    if (pick.size() >= static_cast<std::size_t>(in.max_forecasts)) break;
    if (std::find(pick.begin(), pick.end(), &s) == pick.end() && s.has_state) pick.push_back(&s);
  }
  if (pick.size() > static_cast<std::size_t>(in.max_forecasts)) pick.resize(static_cast<std::size_t>(in.max_forecasts));
  o << "<section><h2>Forecasts (next " << sig(in.forecast_s / planning::kMonth_s, 3)
    << " months, earliest due first)</h2><div class=\"forecasts\">";
  for (const PlanSegment* s : pick) forecast_chart(o, *s, f, in.now, in.forecast_s);
  o << "</div></section>\n";
}

void segment_table(std::ostream& o, const ReportInput& in, const planning::Forecaster& f) {
  constexpr std::size_t kMax = 2000;
  o << "<section><h2>Segments: state and traffic</h2><div class=\"scroll\"><table id=\"segments\"><tr><th>segment</th><th>line</th>"
       "<th>chainage (km)</th><th>status</th><th>P50 (mm)</th><th>P10-P90 (mm)</th><th>warning / limit (mm)</th>"
       "<th>P50 limit date</th><th>axles/day</th><th>mean axle (t)</th><th>MGT/year</th>"
       "<th>last maintenance</th></tr>";
  std::size_t k = 0;
  for (const PlanSegment& s : in.segments) {
    if (++k > kMax) break;
    const double n = f.calibration(s).load_exponent;
    const int st = status(s);
    o << "<tr data-segment=\"" << xml_escape(s.id) << "\"><td>" << xml_escape(s.id) << "</td><td>" << xml_escape(s.line)
      << "</td><td class=\"n\">" << num(s.from_m / 1000.0, 4) << "-" << num(s.to_m / 1000.0, 4)
      << "</td><td><span class=\"st s" << st << "\">" << status_name(st) << "</span></td>";
    o << "<td class=\"n\">" << num(s.settlement_mm[1]) << "</td><td class=\"n\">" << num(s.settlement_mm[0]) << "-"
      << num(s.settlement_mm[2]) << "</td><td class=\"n\">" << num(s.warning_mm) << " / " << num(s.limit_mm) << "</td>";
    o << "<td>" << (s.has_state ? date_or_dash(f.limit_dates(s, {}).p50) : "no traffic yet") << "</td><td class=\"n\">"
      << num(planning::axles_per_day(s, f.settings())) << "</td><td class=\"n\">"
      << num(planning::mean_axle_t(s, f.settings(), n)) << "</td><td class=\"n\">"
      << num(planning::mgt_per_year(s, f.settings(), n)) << "</td><td>"
      << (s.last_maintenance_utime > 0 ? iso_date(s.last_maintenance_utime) : "-") << "</td></tr>";
  }
  o << "</table></div>";
  if (in.segments.size() > kMax) o << "<p class=\"note\">First " << kMax << " of " << in.segments.size() << " segments.</p>";
  o << "</section>\n";
}

// One segment's measured settlement (points with +-1 sigma bars) beside the forecast they were
// compared with: the calibration's P50 at each point's time (dashed) and the posterior's P50
// there (theta_p50 times it), over the span of the measurements.
void measured_chart(std::ostream& o, const PlanSegment& s, const planning::MeasuredPoint* m, std::size_t n) {
  const std::int64_t t0 = m[0].utime, t1 = std::max<std::int64_t>(m[n - 1].utime, t0 + 86400000000LL);
  const double theta = s.posterior.theta[1];
  double top = 1.0;
  for (std::size_t k = 0; k < n; ++k)
    top = std::max({top, m[k].settlement_mm + m[k].sigma_mm, theta * m[k].forecast_mm, m[k].forecast_mm});
  Frame f{440, 220, 52, 26, 26, 38};
  const double days = 1e-6 * static_cast<double>(t1 - t0) / planning::kDay_s;
  const Scale x{0, days, f.x0(), f.x1()};
  const auto yt = nice_ticks(0, top * 1.08, 5);
  const Scale y{0, std::max(yt.back(), top * 1.08), f.y0(), f.y1()};
  auto day = [&](std::int64_t t) { return x(1e-6 * static_cast<double>(t - t0) / planning::kDay_s); };
  o << "<svg class=\"measured-chart\" viewBox=\"0 0 " << f.width << " " << f.height << "\" data-segment=\""
    << xml_escape(s.id) << "\"><title>Measured settlement of " << xml_escape(s.id) << "</title>";
  o << "<text x=\"" << f.x0() << "\" y=\"16\" class=\"title\">" << xml_escape(s.id) << ": " << n
    << " measured, theta P50 " << num(theta) << " (P10-P90 " << num(s.posterior.theta[0]) << "-"
    << num(s.posterior.theta[2]) << ")</text>";
  axes(o, f, x, y, nice_ticks(0, days, 6), yt, [](double d) { return sig(d, 3) + " d"; }, "days from " + iso_date(t0),
       "mm");
  o << "<path class=\"calfc\" d=\"";
  for (std::size_t k = 0; k < n; ++k) o << (k ? "L" : "M") << day(m[k].utime) << " " << y(m[k].forecast_mm);
  o << "\"/><path class=\"p50\" d=\"";
  for (std::size_t k = 0; k < n; ++k) o << (k ? "L" : "M") << day(m[k].utime) << " " << y(theta * m[k].forecast_mm);
  o << "\"/>";
  for (std::size_t k = 0; k < n; ++k) {
    const double px = day(m[k].utime);
    o << "<line class=\"sigma\" x1=\"" << px << "\" x2=\"" << px << "\" y1=\"" << y(m[k].settlement_mm - m[k].sigma_mm)
      << "\" y2=\"" << y(m[k].settlement_mm + m[k].sigma_mm) << "\"/><circle class=\"measured\" cx=\"" << px << "\" cy=\""
      << y(m[k].settlement_mm) << "\" r=\"3\"><title>" << planning::iso_utc(m[k].utime) << ": " << num(m[k].settlement_mm)
      << " +- " << num(m[k].sigma_mm) << " mm (" << xml_escape(m[k].kind) << "), forecast " << num(m[k].forecast_mm)
      << " mm</title></circle>";
  }
  o << "<g class=\"legend\" transform=\"translate(" << f.x0() + 8 << "," << f.y1() + 12 << ")\">"
    << "<circle class=\"measured\" cx=\"4\" cy=\"-3\" r=\"3\"/><text x=\"12\" y=\"1\">measured +-1 sigma</text>"
    << "<line class=\"calfc\" x1=\"130\" x2=\"148\" y1=\"-3\" y2=\"-3\"/><text x=\"154\" y=\"1\">calibration P50</text>"
    << "<line class=\"p50\" x1=\"250\" x2=\"268\" y1=\"-3\" y2=\"-3\"/><text x=\"274\" y=\"1\">posterior P50</text></g>";
  o << "</svg>\n";
}

void measured_section(std::ostream& o, const ReportInput& in) {
  if (in.measurements.empty()) return;
  std::map<std::string, const PlanSegment*> by_id;
  for (const PlanSegment& s : in.segments) by_id[s.id] = &s;
  o << "<section><h2>Measured settlement beside the forecast</h2><p class=\"note\">Each measured point (with its "
       "standard deviation) beside the calibration's P50 forecast for that time and the P50 the runtime now "
       "predicts there from what the measurements taught it (runtime/README.md, \"Measured settlement\").</p>"
       "<div class=\"forecasts\">";
  int shown = 0;
  for (std::size_t a = 0; a < in.measurements.size() && shown < in.max_forecasts;) {
    std::size_t b = a;
    while (b < in.measurements.size() && in.measurements[b].segment_id == in.measurements[a].segment_id) ++b;
    const auto it = by_id.find(in.measurements[a].segment_id);
    if (it != by_id.end()) {
      measured_chart(o, *it->second, &in.measurements[a], b - a);
      ++shown;
    }
    a = b;
  }
  o << "</div></section>\n";
}

void maintenance_section(std::ostream& o, const ReportInput& in) {
  o << "<section><h2>Recent maintenance</h2>";
  if (in.maintenance.empty()) {
    o << "<p class=\"note\">No tamping or renewal recorded.</p></section>\n";
    return;
  }
  o << "<table id=\"maintenance\"><tr><th>date (UTC)</th><th>segment</th><th>kind</th></tr>";
  for (const auto& m : in.maintenance) {
    o << "<tr><td>" << planning::iso_utc(m.utime) << "</td><td>" << xml_escape(m.segment_id) << "</td><td>"
      << xml_escape(m.kind) << "</td></tr>";
  }
  o << "</table></section>\n";
}

void calibration_section(std::ostream& o, const ReportInput& in) {
  o << "<section><h2>Calibration provenance</h2><table id=\"calibration\"><tr><th>id</th><th>created</th><th>law</th>"
       "<th>P10</th><th>P50</th><th>P90</th><th>load exponent</th><th>breakage</th><th>data / simulations</th>"
       "<th>code</th></tr>";
  for (const auto& [id, c] : in.calibrations) {
    o << "<tr><td class=\"n\">" << id << "</td><td>" << xml_escape(c.created_utc) << "</td><td>" << xml_escape(c.law)
      << "</td>";
    for (const auto& p : c.params) o << "<td><code>" << xml_escape(round_params(p)) << "</code></td>";
    o << "<td class=\"n\">" << sig(c.cal.load_exponent, 3) << "</td><td>"
      << xml_escape(c.breakage_law.empty() ? "-" : c.breakage_law + " " + round_params(c.breakage_params)) << "</td><td>"
      << xml_escape(c.data.empty() ? "-" : c.data) << "</td><td>" << xml_escape(c.code_version.empty() ? "-" : c.code_version)
      << "</td></tr>";
  }
  o << "</table>";
  for (const auto& [id, c] : in.calibrations) {
    if (c.record_json.empty()) continue;
    o << "<details><summary>calibration " << id << ": full record</summary><pre>" << xml_escape(c.record_json.substr(0, 20000))
      << "</pre></details>";
  }
  o << "<p class=\"note\">Settlement S = F s(N) with F = (q/q<sub>ref</sub>)<sup>n</sup>, n the load exponent; mixed "
       "traffic by strain hardening (runtime/README.md).</p></section>\n";
}

}  // namespace

void write_report(const ReportInput& in, const planning::Forecaster& f, std::ostream& out) {
  const std::vector<Due> due = due_list(in, f);
  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Track settlement report</title>"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><style>"
      << kStyle << "</style></head><body>\n";
  header(out, in, due);
  line_sections(out, in);
  due_section(out, in, due, f);
  forecast_section(out, in, due, f);
  segment_table(out, in, f);
  measured_section(out, in);
  maintenance_section(out, in);
  calibration_section(out, in);
  out << "<p class=\"note\">Written by tracksettle-report from the runtime's database (read-only).</p></main></body></html>\n";
}

}  // namespace ts::report
