// Progress lines for long runs: done/total, rate, ETA; printed at most every `interval_s`.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace ts::io {

// Adds the wall time of its scope to `total` (s) however the scope is left: profiles of long runs.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total), t0_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point t0_;
};

class Progress {
 public:
  Progress(std::string what, std::int64_t total, double interval_s = 2.0,
           std::FILE* out = stderr);
  // Cheap to call every step: it reads the clock only every 64 calls.
  void update(std::int64_t done) {
    if ((++calls_ & 63u) == 0) maybe_print(done, false);
  }
  void finish(std::int64_t done) { maybe_print(done, true); }
  void set_enabled(bool on) { enabled_ = on; }

 private:
  void maybe_print(std::int64_t done, bool force);
  std::string what_;
  std::int64_t total_;
  double interval_s_;
  std::FILE* out_;
  std::uint64_t calls_ = 0;
  bool enabled_ = true;
  std::int64_t start_done_ = -1;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace ts::io
