// tracksettle-traffic's timetable mode and CSV replay (tools/traffic/timetable.hpp): determinism,
// Poisson train counts, cumulative wayside counters with restarts, travel time along the line,
// and the record -> replay round trip.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "timetable.hpp"

using ts::traffic::Count;

namespace {

constexpr std::int64_t kStart = 1798761600000000LL;  // 2027-01-01

std::vector<Count> run(const ts::traffic::Timetable& tt, double days) {
  std::vector<Count> out;
  ts::traffic::run_timetable(tt, kStart, days * 86400.0, [&](const Count& c) { out.push_back(c); });
  return out;
}

}  // namespace

TEST_CASE("timetable: deterministic per seed, Poisson counts, cumulative bins, travel time", "[traffic]") {
  auto tt = ts::traffic::heavy_haul();
  const auto a = run(tt, 200), b = run(tt, 200);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].utime == b[i].utime);
    CHECK(a[i].axles == b[i].axles);
  }
  tt.seed = 2;
  CHECK(run(tt, 200).front().utime != a.front().utime);
  // Final counts per segment: every train passes every segment, 208 axles a train. 12 trains a
  // day of each kind over 200 days: 2400 expected, Poisson sd 49; 5 sd allowed.
  std::map<std::string, Count> last;
  std::int64_t t = 0;
  std::map<std::string, std::int64_t> seq;
  for (const Count& c : a) {
    CHECK(c.utime >= t);  // in time order
    t = c.utime;
    CHECK(c.seq == ++seq[c.segment]);  // seq counts up by one per station and segment
    if (last.count(c.segment)) {
      for (std::size_t k = 0; k < 2; ++k) CHECK(c.axles[k] >= last[c.segment].axles[k]);  // cumulative
    }
    last[c.segment] = c;
  }
  REQUIRE(last.size() == 20);
  REQUIRE(a.front().axle_load_t == std::vector<float>{5.0f, 30.0f});
  for (const auto& [seg, c] : last) {
    CHECK(c.axles == last.begin()->second.axles);  // the same trains over every segment
    for (std::size_t k = 0; k < 2; ++k) {
      CHECK(c.axles[k] % 208 == 0);
      CHECK(std::abs(static_cast<double>(c.axles[k] / 208) - 2400.0) < 5 * std::sqrt(2400.0));
    }
  }
  // A loaded train (60 km/h) reaches the next 200 m segment 12 s later, an empty one (80) 9 s.
  for (std::size_t i = 0; i + 1 < a.size(); ++i) {
    if (a[i].segment != "seg-0") continue;
    const bool loaded = a[i].speed_kmh == 60.0f;
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      if (a[j].segment == "seg-1" && a[j].speed_kmh == a[i].speed_kmh) {
        CHECK(a[j].utime - a[i].utime == (loaded ? 12000000 : 9000000));
        break;
      }
    }
    break;
  }
}

TEST_CASE("timetable: counter restarts start a new boot from zero and lose no axle", "[traffic]") {
  auto tt = ts::traffic::heavy_haul();
  tt.segments = 4;
  tt.segments_per_station = 2;  // src-0 counts seg-0 and seg-1
  tt.restarts_per_year = 20;
  const auto a = run(tt, 365);
  std::map<std::string, Count> last;
  int restarts = 0;
  std::int64_t before_total = 0;  // axles counted in finished boots, seg-0
  for (const Count& c : a) {
    auto it = last.find(c.segment);
    if (it != last.end() && c.boot_id != it->second.boot_id) {
      CHECK(c.boot_id > it->second.boot_id);
      CHECK(c.seq == 1);
      CHECK(c.axles[0] + c.axles[1] == 208);  // one train since the restart
      if (c.segment == "seg-0") {
        ++restarts;
        before_total += it->second.axles[0] + it->second.axles[1];
      }
    }
    if (c.segment == "seg-0" || c.segment == "seg-1") CHECK(c.station == "src-0");
    last[c.segment] = c;
  }
  CHECK(restarts > 5);  // 20 a year expected
  // seg-0 and seg-1 restart together (same station); seg-0 over all boots saw every train.
  CHECK(last["seg-0"].boot_id == last["seg-1"].boot_id);
  const std::int64_t trains = static_cast<std::int64_t>(std::count_if(a.begin(), a.end(), [](const Count& c) {
    return c.segment == "seg-3";
  }));
  CHECK(before_total + last["seg-0"].axles[0] + last["seg-0"].axles[1] == 208 * trains);
}

TEST_CASE("timetable CSV: recorded passages replay to the same cumulative counts", "[traffic]") {
  auto tt = ts::traffic::heavy_haul();
  tt.segments = 3;
  const auto a = run(tt, 10);
  const std::string csv = (std::filesystem::temp_directory_path() / "ts_traffic_replay.csv").string();
  {
    std::ofstream o(csv);
    o << "time,station,segment,5,30\n";
    std::map<std::string, std::vector<std::int64_t>> prev;
    for (const Count& c : a) {
      auto& p = prev[c.segment];
      p.resize(2, 0);
      o << c.utime << "," << c.station << "," << c.segment << ","
        << c.axles[0] - p[0] << "," << c.axles[1] - p[1] << "\n";
      p = c.axles;
    }
  }
  std::vector<Count> b;
  ts::traffic::replay_csv(csv, [&](const Count& c) { b.push_back(c); });
  REQUIRE(b.size() == a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(b[i].utime == a[i].utime);
    CHECK(b[i].segment == a[i].segment);
    CHECK(b[i].seq == a[i].seq);
    CHECK(b[i].axles == a[i].axles);
  }
  SECTION("bad files name the line and the problem") {
    auto fails = [&](const std::string& text, const std::string& what) {
      { std::ofstream(csv) << text; }
      try {
        ts::traffic::replay_csv(csv, [](const Count&) {});
        FAIL("accepted: " << text);
      } catch (const std::runtime_error& e) {
        INFO(e.what());
        CHECK(std::string(e.what()).find(what) != std::string::npos);
      }
    };
    fails("when,station,segment,30\n", ":1: expected the header");
    fails("time,station,segment,30,5\n", "ascending axle loads");
    fails("time,station,segment,30\n2027-01-01,s,g,4\n2026-12-31,s,g,4\n", ":3: time goes back");
    fails("time,station,segment,30\n2027-01-01,s,g,-4\n", ":2: column 4");
    fails("time,station,segment,30\nyesterday,s,g,4\n", ":2: time");
  }
}

TEST_CASE("timetable TOML: trains read, unknown keys and bad values named", "[traffic]") {
  const std::string f = (std::filesystem::temp_directory_path() / "ts_traffic.toml").string();
  { std::ofstream(f) << "seed = 7\nsegments = 5\n[[train]]\nname = \"ore\"\naxle_t = 32.5\naxles = 240\nper_day = 8\nspeed_kmh = 70\n"; }
  const auto tt = ts::traffic::load_timetable(f);
  REQUIRE(tt.trains.size() == 1);
  CHECK(tt.trains[0].axle_t == 32.5);
  CHECK(tt.trains[0].axles == 240);
  CHECK(tt.segments == 5);
  CHECK(tt.seed == 7);
  { std::ofstream(f) << "[[train]]\naxle_t = 30\nwagons = 3\n"; }
  CHECK_THROWS_WITH(ts::traffic::load_timetable(f), Catch::Contains("train[0].wagons: unknown key"));
  { std::ofstream(f) << "[[train]]\naxle_t = 300\n"; }
  CHECK_THROWS_WITH(ts::traffic::load_timetable(f), Catch::Contains("train[0].axle_t: must be in"));
  { std::ofstream(f) << "segments = 3\n"; }
  CHECK_THROWS_WITH(ts::traffic::load_timetable(f), Catch::Contains("train: expected [[train]]"));
}
