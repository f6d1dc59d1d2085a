// Time functions for loads, servo targets and prescribed velocities: one library for the DEM
// and the FE (a dimensionless factor f(t) that a user multiplies by an amplitude).
//
//   constant   f = 1
//   ramp       f = clamp((t - start) / duration, 0, 1)             (duration 0: a step at start)
//   haversine  f = (1 - cos 2 pi freq (t - start)) / 2 for start <= t <= start + cycles / freq,
//              0 before; cycles = 0 runs forever, after the last cycle f = 0
//   pulse      f = sin^2(pi (t - start) / duration) on [start, start + duration], else 0
//              (a single smooth pulse, as the FE absorption tests apply)
//   table      piecewise linear through (t_k, f_k), held constant outside (a CSV history)
#pragma once

#include <string>
#include <vector>

namespace ts::io {

class Table;

struct TimeFunction {
  enum class Kind { Constant, Ramp, Haversine, Pulse, Table };
  Kind kind = Kind::Constant;
  double start = 0.0;       // s
  double duration = 0.0;    // s (ramp rise time, pulse length)
  double frequency = 0.0;   // Hz (haversine)
  double cycles = 0.0;      // haversine cycles; 0 = forever
  std::vector<double> table_t, table_f;  // table: increasing times (s) and factors
  std::string file;                      // table read from this CSV (an input of the run), or empty

  double at(double t) const;
  // One line for logs and run summaries, e.g. "haversine 15 Hz, 10 cycles from 0 s".
  std::string describe() const;

  static TimeFunction constant() { return {}; }
  static TimeFunction ramp(double duration, double start = 0.0);
  static TimeFunction haversine(double frequency, double cycles = 0.0, double start = 0.0);
  static TimeFunction pulse(double duration, double start = 0.0);
  static TimeFunction tabulated(std::vector<double> t, std::vector<double> f);
};

// Reads a time function from a TOML table:
//   type = "constant" | "ramp" | "haversine" | "pulse" | "table"
//   start = 0.0, duration (ramp, pulse), frequency and cycles (haversine),
//   points = [t0, f0, t1, f1, ...] or file = "history.csv" (table: two columns t, f with a
//   header line; a relative path is taken from the directory of the TOML file).
// Errors name the key (io::InputError). Does not call finish() on the table.
TimeFunction read_time_function(const Table& t, const char* fallback_type = "constant");

// A table history from `points_key = [t0, f0, t1, f1, ...]` or `file_key = "x.csv"` (relative
// to the TOML file), exactly one of them; errors name the key.
void read_table(const Table& t, const char* points_key, const char* file_key, std::vector<double>& times,
                std::vector<double>& values, std::string* file_read = nullptr);

// Piecewise-linear interpolation through (t_k, f_k), held constant outside; 0 when empty.
double interpolate(const std::vector<double>& t, const std::vector<double>& f, double x);

// Reads a two-column CSV history (header line, then `t,f` rows with increasing t).
void read_history_csv(const std::string& path, std::vector<double>& t, std::vector<double>& f);

}  // namespace ts::io
