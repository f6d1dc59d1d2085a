#include "common/time_function.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/input.hpp"

namespace ts::io {

TimeFunction TimeFunction::ramp(double duration, double start) {
  TimeFunction f;
  f.kind = Kind::Ramp;
  f.duration = duration;
  f.start = start;
  return f;
}

TimeFunction TimeFunction::haversine(double frequency, double cycles, double start) {
  TimeFunction f;
  f.kind = Kind::Haversine;
  f.frequency = frequency;
  f.cycles = cycles;
  f.start = start;
  return f;
}

TimeFunction TimeFunction::pulse(double duration, double start) {
  TimeFunction f;
  f.kind = Kind::Pulse;
  f.duration = duration;
  f.start = start;
  return f;
}

TimeFunction TimeFunction::tabulated(std::vector<double> t, std::vector<double> v) {
  TimeFunction f;
  f.kind = Kind::Table;
  f.table_t = std::move(t);
  f.table_f = std::move(v);
  return f;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& f, double x) {
  if (t.empty()) return 0.0;
  if (x <= t.front()) return f.front();
  if (x >= t.back()) return f.back();
  const auto it = std::upper_bound(t.begin(), t.end(), x);
  const std::size_t k = static_cast<std::size_t>(it - t.begin());
  const double u = (x - t[k - 1]) / (t[k] - t[k - 1]);
  return (1.0 - u) * f[k - 1] + u * f[k];
}

double TimeFunction::at(double t) const {
  const double s = t - start;
  switch (kind) {
    case Kind::Constant:
      return 1.0;
    case Kind::Ramp:
      if (s < 0.0) return 0.0;
      return duration > 0.0 ? std::min(1.0, s / duration) : 1.0;
    case Kind::Haversine:
      if (s < 0.0 || (cycles > 0.0 && s * frequency > cycles)) return 0.0;
      return 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * frequency * s));
    case Kind::Pulse: {
      if (s < 0.0 || s > duration) return 0.0;
      const double v = std::sin(std::numbers::pi * s / duration);
      return v * v;
    }
    case Kind::Table:
      return interpolate(table_t, table_f, t);
  }
  return 1.0;
}

std::string TimeFunction::describe() const {
  std::ostringstream o;
  o.precision(4);
  switch (kind) {
    case Kind::Constant: o << "constant"; break;
    case Kind::Ramp: o << "ramp over " << duration << " s from " << start << " s"; break;
    case Kind::Haversine:
      o << "haversine " << frequency << " Hz, ";
      if (cycles > 0.0) o << cycles << " cycles"; else o << "unbounded";
      o << " from " << start << " s";
      break;
    case Kind::Pulse: o << "sin^2 pulse of " << duration << " s from " << start << " s"; break;
    case Kind::Table: o << "table of " << table_t.size() << " points"; break;
  }
  return o.str();
}

void read_history_csv(const std::string& path, std::vector<double>& t, std::vector<double>& f) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the history file");
  std::string line;
  std::getline(in, line);  // header
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    std::istringstream s(line);
    double a = 0.0, b = 0.0;
    char comma = 0;
    if (!(s >> a >> comma >> b) || comma != ',' || !std::isfinite(a) || !std::isfinite(b)) {
      throw InputError(path + ": line " + std::to_string(row) + ": expected \"t,f\" (two numbers)");
    }
    if (!t.empty() && !(a > t.back())) {
      throw InputError(path + ": line " + std::to_string(row) + ": times must increase");
    }
    t.push_back(a);
    f.push_back(b);
  }
  if (t.empty()) throw InputError(path + ": the history has no rows");
}

void read_table(const Table& t, const char* points_key, const char* file_key, std::vector<double>& times,
                std::vector<double>& values, std::string* file_read) {
  if (t.has(points_key) == t.has(file_key))
    t.fail(points_key, std::string("a table takes ") + points_key + " = [t0, f0, ...] or " + file_key + " = \"x.csv\"");
  if (t.has(points_key)) {
    const std::vector<double> flat = t.numbers(points_key);
    if (flat.size() < 2 || flat.size() % 2 != 0) t.fail(points_key, "expected a flat list [t0, f0, t1, f1, ...]");
    for (std::size_t k = 0; k < flat.size(); k += 2) {
      if (k > 0 && !(flat[k] > flat[k - 2])) t.fail(points_key, "times must increase");
      times.push_back(flat[k]);
      values.push_back(flat[k + 1]);
    }
    return;
  }
  std::filesystem::path p = t.string(file_key);
  if (p.is_relative()) p = std::filesystem::path(t.file()).parent_path() / p;
  read_history_csv(p.string(), times, values);
  if (file_read) *file_read = p.string();
}

TimeFunction read_time_function(const Table& t, const char* fallback_type) {
  static_assert(static_cast<int>(TimeFunction::Kind::Table) == 4);
  TimeFunction f;
  f.kind = static_cast<TimeFunction::Kind>(
      t.choice("type", {"constant", "ramp", "haversine", "pulse", "table"},
               static_cast<std::size_t>(std::string_view(fallback_type) == "haversine" ? 2 : 0)));
  f.start = t.number_or("start", 0.0);
  if (!std::isfinite(f.start)) t.fail("start", "must be a finite time (s)");
  using K = TimeFunction::Kind;
  if (f.kind == K::Ramp || f.kind == K::Pulse) {
    f.duration = f.kind == K::Ramp ? t.number_or("duration", 0.0) : t.number("duration");
    if (f.kind == K::Ramp ? !(f.duration >= 0.0) : !(f.duration > 0.0))
      t.fail("duration", f.kind == K::Ramp ? "must be >= 0 (s)" : "must be > 0 (s)");
  }
  if (f.kind == K::Haversine) {
    f.frequency = t.number("frequency");
    if (!(f.frequency > 0.0)) t.fail("frequency", "must be > 0 (Hz)");
    f.cycles = t.number_or("cycles", 0.0);
    if (!(f.cycles >= 0.0)) t.fail("cycles", "must be >= 0 (0 = forever)");
  }
  if (f.kind == K::Table) read_table(t, "points", "file", f.table_t, f.table_f, &f.file);
  return f;
}

}  // namespace ts::io
