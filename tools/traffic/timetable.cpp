#include "timetable.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <queue>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

#include "timefmt.hpp"

namespace ts::traffic {

Timetable heavy_haul() {
  Timetable t;
  t.trains = {{"loaded", 30.0, 208, 12.0, 60.0}, {"empty", 5.0, 208, 12.0, 80.0}};
  return t;
}

namespace {

struct Reader {
  const toml::table& t;
  std::string file, where;
  std::set<std::string> used{};
  [[noreturn]] void bad(const std::string& key, const std::string& why) const {
    throw std::runtime_error(file + ": " + where + key + ": " + why);
  }
  double num(const char* key, double fallback, double lo, double hi) {
    used.insert(key);
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    const auto v = n->value<double>();
    if (!v || !std::isfinite(*v)) bad(key, "expected a number");
    if (*v < lo || *v > hi) bad(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *v;
  }
  std::string str(const char* key, const std::string& fallback) {
    used.insert(key);
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    const auto v = n->value<std::string>();
    if (!v || v->empty()) bad(key, "expected a non-empty string");
    return *v;
  }
  void finish() const {
    for (const auto& [k, v] : t) {
      if (!used.count(std::string(k.str()))) bad(std::string(k.str()), "unknown key");
    }
  }
};

}  // namespace

Timetable load_timetable(const std::string& file) {
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(file + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  Timetable tt;
  Reader r{root, file, ""};
  tt.seed = static_cast<std::uint64_t>(r.num("seed", 1, 0, 9e15));
  tt.segments = static_cast<int>(r.num("segments", 20, 1, 1e6));
  tt.segment_prefix = r.str("segment_prefix", tt.segment_prefix);
  tt.segment_m = r.num("segment_m", tt.segment_m, 1, 1e5);
  tt.segments_per_station = static_cast<int>(r.num("segments_per_station", 1, 1, 1e6));
  tt.station_prefix = r.str("station_prefix", tt.station_prefix);
  tt.restarts_per_year = r.num("restarts_per_year", 0, 0, 365);
  r.used.insert("train");
  const toml::array* trains = root["train"].as_array();
  if (!trains || trains->empty()) r.bad("train", "expected [[train]] tables (name, axle_t, axles, per_day, speed_kmh)");
  for (std::size_t i = 0; i < trains->size(); ++i) {
    const toml::table* t = (*trains)[i].as_table();
    if (!t) r.bad("train", "expected [[train]] tables");
    Reader tr{*t, file, "train[" + std::to_string(i) + "]."};
    TrainType x;
    x.name = tr.str("name", "train " + std::to_string(i));
    x.axle_t = tr.num("axle_t", 30, 0.1, 80);
    x.axles = static_cast<int>(tr.num("axles", 208, 1, 10000));
    x.per_day = tr.num("per_day", 10, 0, 10000);
    x.speed_kmh = tr.num("speed_kmh", 60, 1, 400);
    tr.finish();
    tt.trains.push_back(x);
  }
  r.finish();
  return tt;
}

namespace {

// Cumulative counters of one (station, segment) pair.
struct Counter {
  std::int64_t boot_id = 1, seq = 0;
  std::vector<std::int64_t> axles;
};

struct Event {  // a train reaching a segment
  std::int64_t utime;
  std::size_t train, segment;
  bool operator>(const Event& o) const { return utime != o.utime ? utime > o.utime : segment > o.segment; }
};

}  // namespace

void run_timetable(const Timetable& tt, std::int64_t start_utime, double duration_s,
                   const std::function<void(const Count&)>& emit) {
  // Bins: the distinct axle loads of the train types, ascending.
  std::vector<float> loads;
  for (const TrainType& t : tt.trains) loads.push_back(static_cast<float>(t.axle_t));
  std::sort(loads.begin(), loads.end());
  loads.erase(std::unique(loads.begin(), loads.end()), loads.end());
  std::vector<std::size_t> bin_of(tt.trains.size());
  for (std::size_t i = 0; i < tt.trains.size(); ++i) {
    bin_of[i] = static_cast<std::size_t>(std::lower_bound(loads.begin(), loads.end(), static_cast<float>(tt.trains[i].axle_t)) - loads.begin());
  }
  const std::size_t n_seg = static_cast<std::size_t>(tt.segments);
  const std::size_t n_st = (n_seg + tt.segments_per_station - 1) / static_cast<std::size_t>(tt.segments_per_station);
  std::vector<Counter> counters(n_seg);
  for (Counter& c : counters) c.axles.assign(loads.size(), 0);
  std::mt19937_64 rng(tt.seed);
  // Train departures (Poisson per type), each becoming one event per segment along the line;
  // station restarts (Poisson per station).
  const std::int64_t end = start_utime + static_cast<std::int64_t>(duration_s * 1e6);
  std::vector<double> next_train(tt.trains.size());
  auto gap_s = [&](double per_day) { return std::exponential_distribution<double>(per_day / 86400.0)(rng); };
  for (std::size_t i = 0; i < tt.trains.size(); ++i) next_train[i] = tt.trains[i].per_day > 0 ? gap_s(tt.trains[i].per_day) : INFINITY;
  std::vector<double> next_restart(n_st, INFINITY);
  const double restart_per_day = tt.restarts_per_year / 365.25;
  if (restart_per_day > 0) for (double& r : next_restart) r = gap_s(restart_per_day);
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> events;
  Count out;
  out.axle_load_t = loads;
  auto station_of = [&](std::size_t seg) { return seg / static_cast<std::size_t>(tt.segments_per_station); };
  auto t_us = [&](double s) { return start_utime + static_cast<std::int64_t>(s * 1e6); };
  for (;;) {
    // The earliest of: next departure, next restart, next queued passage.
    std::size_t ti = 0;
    for (std::size_t i = 1; i < next_train.size(); ++i) ti = next_train[i] < next_train[ti] ? i : ti;
    std::size_t si = 0;
    for (std::size_t j = 1; j < n_st; ++j) si = next_restart[j] < next_restart[si] ? j : si;
    const std::int64_t t_dep = std::isfinite(next_train[ti]) ? t_us(next_train[ti]) : INT64_MAX;
    const std::int64_t t_rst = std::isfinite(next_restart[si]) ? t_us(next_restart[si]) : INT64_MAX;
    const std::int64_t t_ev = events.empty() ? INT64_MAX : events.top().utime;
    const std::int64_t t = std::min({t_dep, t_rst, t_ev});
    if (t >= end) break;
    if (t == t_ev) {
      const Event e = events.top();
      events.pop();
      Counter& c = counters[e.segment];
      c.axles[bin_of[e.train]] += tt.trains[e.train].axles;
      ++c.seq;
      out.utime = e.utime;
      out.station = tt.station_prefix + std::to_string(station_of(e.segment));
      out.segment = tt.segment_prefix + std::to_string(e.segment);
      out.boot_id = c.boot_id;
      out.seq = c.seq;
      out.axles = c.axles;
      out.speed_kmh = static_cast<float>(tt.trains[e.train].speed_kmh);
      emit(out);
    } else if (t == t_dep) {
      const TrainType& tr = tt.trains[ti];
      const double per_segment_s = tt.segment_m / (tr.speed_kmh / 3.6);
      for (std::size_t k = 0; k < n_seg; ++k) events.push({t + static_cast<std::int64_t>(static_cast<double>(k) * per_segment_s * 1e6), ti, k});
      next_train[ti] += gap_s(tr.per_day);
    } else {
      // The station's counters restart: a new boot (its boot time), counts from zero.
      for (std::size_t k = si * tt.segments_per_station; k < std::min(n_seg, (si + 1) * tt.segments_per_station); ++k) {
        counters[k].boot_id = t;
        counters[k].seq = 0;
        std::fill(counters[k].axles.begin(), counters[k].axles.end(), 0);
      }
      next_restart[si] += gap_s(restart_per_day);
    }
  }
}

void replay_csv(const std::string& file, const std::function<void(const Count&)>& emit) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open");
  std::string line;
  int n = 0;
  auto fields = [](const std::string& s) {
    std::vector<std::string> f;
    std::stringstream ss(s);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (!s.empty() && s.back() == ',') f.emplace_back();
    return f;
  };
  if (!std::getline(in, line)) throw std::runtime_error(file + ":1: empty file");
  ++n;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto head = fields(line);
  if (head.size() < 4 || head[0] != "time" || head[1] != "station" || head[2] != "segment") {
    throw std::runtime_error(file + ":1: expected the header time,station,segment,<axle load t>,...");
  }
  Count out;
  for (std::size_t k = 3; k < head.size(); ++k) {
    char* end = nullptr;
    const double v = std::strtod(head[k].c_str(), &end);
    if (head[k].empty() || *end != '\0' || !(v > 0) || v > 80 || (!out.axle_load_t.empty() && !(v > out.axle_load_t.back()))) {
      throw std::runtime_error(file + ":1: column " + std::to_string(k + 1) + " \"" + head[k] +
                               "\": expected ascending axle loads in tonnes (0, 80]");
    }
    out.axle_load_t.push_back(static_cast<float>(v));
  }
  std::map<std::pair<std::string, std::string>, Counter> counters;
  std::int64_t last = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string at = file + ":" + std::to_string(n) + ": ";
    const auto f = fields(line);
    if (f.size() != head.size()) throw std::runtime_error(at + "expected " + std::to_string(head.size()) + " fields");
    std::int64_t t = 0;
    if (f[0].find('-') != std::string::npos) {
      if (const std::string e = planning::parse_time(f[0], t); !e.empty()) throw std::runtime_error(at + "time: " + e);
    } else {
      char* end = nullptr;
      t = std::strtoll(f[0].c_str(), &end, 10);
      if (f[0].empty() || *end != '\0' || t <= 0) throw std::runtime_error(at + "time \"" + f[0] + "\": expected ISO 8601 UTC or microseconds");
    }
    if (t < last) throw std::runtime_error(at + "time goes back (rows must be in time order)");
    last = t;
    if (f[1].empty() || f[2].empty() || f[1].size() > 63 || f[2].size() > 63) throw std::runtime_error(at + "station and segment: 1-63 characters");
    Counter& c = counters[{f[1], f[2]}];
    c.axles.resize(out.axle_load_t.size(), 0);
    for (std::size_t k = 3; k < f.size(); ++k) {
      char* end = nullptr;
      const long long a = std::strtoll(f[k].c_str(), &end, 10);
      if (f[k].empty() || *end != '\0' || a < 0) throw std::runtime_error(at + "column " + std::to_string(k + 1) + ": expected axles >= 0");
      c.axles[k - 3] += a;
    }
    ++c.seq;
    out.utime = t;
    out.station = f[1];
    out.segment = f[2];
    out.boot_id = c.boot_id;
    out.seq = c.seq;
    out.axles = c.axles;
    emit(out);
  }
}

}  // namespace ts::traffic
