// tracksettle-report's page against the database it was written from: structure (one chart per
// line, the sections, nothing fetched from a network), the drawn settlement of every segment
// read back through the chart's own scale, the due list's order, and rounded numbers.
#include <catch2/catch.hpp>

#include <sqlite3.h>

#include <regex>
#include <sstream>

#include "plan_fixture.hpp"
#include "decode.hpp"
#include "report.hpp"
#include "table.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

using namespace plan_test;

namespace {

SegmentSpec seg(const std::string& id, const std::string& line, double from, double s50, double days) {
  SegmentSpec s;
  s.id = id;
  s.line = line;
  s.from_m = from;
  s.to_m = from + 200;
  s.s10 = 0.7 * s50;
  s.s50 = s50;
  s.s90 = std::min(11.9, 1.1 * s50);
  s.rate = rate_for(s50, 12, 2, 2, days);
  return s;
}

std::string page(const std::string& db) {
  ts::planning::LineDb d(db);
  ts::report::ReportInput in;
  in.db_path = db;
  in.segments = d.segments({});
  in.calibrations = d.calibrations();
  in.maintenance = d.maintenance("", 20);
  in.measurements = d.measurements("");
  in.now = d.newest_utime();
  ts::planning::Forecaster f(in.calibrations, {});
  std::ostringstream o;
  ts::report::write_report(in, f, o);
  return o.str();
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("report: structure, drawn settlements, due order and rounding against the database", "[report]") {
  const std::vector<SegmentSpec> segs = {seg("A", "North", 0, 10, 30), seg("B", "North", 200, 9, 10),
                                         seg("C", "North", 400, 3.14159, 400), seg("D", "South", 0, 11, 100)};
  const std::string db = fresh_db("ts_report.sqlite", segs);
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  REQUIRE(sqlite3_exec(h, "UPDATE calibration SET params_p50 = 'a=2.0000000000000004 b=1.9999999999999998', "
                          "code_version = '0.1.0+gdeadbee';"
                          "INSERT INTO maintenance VALUES('C', 1798000000000000, 'tamping')",
                       nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(h);
  const std::string html = page(db);
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(html.find("</html>") != std::string::npos);
  // Self-contained: no scripts, no external style sheets, images or fonts, no URLs at all.
  for (const char* bad : {"<script", "<link", "src=", "url(", "http:", "https:", "@import"}) {
    INFO(bad);
    CHECK(html.find(bad) == std::string::npos);
  }
  CHECK(count(html, "<svg class=\"line-chart\"") == 2);  // North and South
  CHECK(html.find("data-line=\"North\"") != std::string::npos);
  CHECK(count(html, "<svg class=\"forecast\"") == 4);
  for (const char* id : {"due", "segments", "maintenance", "calibration"}) CHECK(html.find(std::string("id=\"") + id) != std::string::npos);

  // Each P50 mark read back through its chart's scale: S = (y0 - y) * mm_per_px. Coordinates are
  // printed with 6 significant digits (error <= 5e-4 px at y < 1000 px), the scale too (5e-6 relative).
  const std::regex chart("data-line=\"([^\"]+)\" data-y0=\"([^\"]+)\" data-mm-per-px=\"([^\"]+)\"");
  const std::regex mark("data-segment=\"([^\"]+)\" d=\"M[^ ]+ ([^H]+)H");
  std::map<std::string, std::pair<double, double>> drawn;  // S, mm per px
  for (auto c = std::sregex_iterator(html.begin(), html.end(), chart); c != std::sregex_iterator(); ++c) {
    const double y0 = std::stod((*c)[2]), mm_per_px = std::stod((*c)[3]);
    const auto from = html.begin() + (*c).position(0);
    const auto to = html.begin() + static_cast<std::ptrdiff_t>(html.find("</svg>", static_cast<std::size_t>((*c).position(0))));
    for (auto m = std::sregex_iterator(from, to, mark); m != std::sregex_iterator(); ++m) {
      drawn[(*m)[1]] = {(y0 - std::stod((*m)[2])) * mm_per_px, mm_per_px};
    }
  }
  REQUIRE(drawn.size() == segs.size());
  for (const auto& s : segs) {
    INFO(s.id);
    const auto [S, mm_per_px] = drawn.at(s.id);
    CHECK(S == Approx(s.s50).margin(5e-4 * mm_per_px + 1e-5 * s.s50));
  }
  // Due within 180 d by P50 date: B (10 d), A (30 d), D (100 d); C (400 d) is not due.
  const auto due_at = html.find("id=\"due\"");
  const std::string due = html.substr(due_at, html.find("</table>", due_at) - due_at);
  const std::regex row("<tr data-segment=\"([^\"]+)\"");
  std::vector<std::string> order;
  for (auto r = std::sregex_iterator(due.begin(), due.end(), row); r != std::sregex_iterator(); ++r) order.push_back((*r)[1]);
  CHECK(order == std::vector<std::string>{"B", "A", "D"});
  // People's numbers: 3 significant digits, parameters 4.
  CHECK(html.find("<td class=\"n\">3.14</td>") != std::string::npos);
  CHECK(html.find("3.14159") == std::string::npos);
  CHECK(html.find("a=2 b=2") != std::string::npos);
  CHECK(html.find("2.0000000000000004") == std::string::npos);
  CHECK(html.find("0.1.0+gdeadbee") != std::string::npos);
  CHECK(html.find("test data") != std::string::npos);  // the calibration's data provenance
}

TEST_CASE("report: measured points beside the forecast they were compared with", "[report][measurement]") {
  const std::string db = fresh_db("ts_report_measured.sqlite", {seg("A", "North", 0, 10, 30), seg("B", "North", 200, 9, 60)});
  CHECK(count(page(db), "class=\"measured\"") == 0);  // nothing measured: no section
  double theta = 0.0;
  {
    ts::runtime::Store st(db);
    ts::runtime::Engine e(st.load_calibration(0), ts::runtime::Settings{});
    st.load(e);
    for (int k = 0; k < 3; ++k) {  // three readings of A, a day apart (its state's time and after)
      tracksettle::settlement_measurement_t m;
      m.utime = kT0 + k * 86400000000LL;
      m.segment_id = "A";
      m.settlement_mm = 11.0 + 0.2 * k;
      m.sigma_mm = 0.5;
      m.source_id = "car-1";
      m.kind = "geometry_car";
      std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
      m.encode(buf.data(), 0, static_cast<int>(buf.size()));
      ts::runtime::Measurement d;
      REQUIRE(ts::runtime::decode_measurement(buf.data(), buf.size(), d));
      REQUIRE(e.measure(d, 0.0) == ts::runtime::Outcome::Applied);
    }
    st.commit(e);
    theta = e.find_segment("A")->posterior.theta[1];
  }
  const std::string html = page(db);
  CHECK(count(html, "Measured settlement beside the forecast") == 1);
  CHECK(count(html, "<svg class=\"measured-chart\"") == 1);
  CHECK(count(html, "<svg class=\"measured-chart\" viewBox=\"0 0 440 220\" data-segment=\"A\"") == 1);
  // Three points with their sigma bars, 11, 11.2 and 11.4 mm in their titles.
  CHECK(count(html, "r=\"3\"><title>") == 3);  // (the legend's circle has no title)
  CHECK(count(html, "<line class=\"sigma\"") == 3);
  for (const char* v : {"Z: 11 +- 0.5 mm", "Z: 11.2 +- 0.5 mm", "Z: 11.4 +- 0.5 mm"}) CHECK(count(html, v) == 1);
  CHECK(count(html, "theta P50 " + ts::planning::sig(theta, 3)) == 1);
}
