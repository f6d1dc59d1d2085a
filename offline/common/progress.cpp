#include "common/progress.hpp"

#include <algorithm>

namespace ts::io {

Progress::Progress(std::string what, std::int64_t total, double interval_s, std::FILE* out)
    : what_(std::move(what)), total_(total), interval_s_(interval_s), out_(out),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

void Progress::maybe_print(std::int64_t done, bool force) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  if (start_done_ < 0) start_done_ = 0;
  double since_last = std::chrono::duration<double>(now - last_).count();
  if (!force && since_last < interval_s_) return;
  last_ = now;
  double elapsed = std::chrono::duration<double>(now - start_).count();
  double rate = elapsed > 0 ? static_cast<double>(done - start_done_) / elapsed : 0.0;
  double eta = rate > 0 ? std::max(0.0, static_cast<double>(total_ - done) / rate) : 0.0;
  if (total_ <= 0) {  // an open-ended run: no percentage, no ETA
    std::fprintf(out_, "%s %lld  %.3g %s/s  elapsed %.1f s\n", what_.c_str(), static_cast<long long>(done), rate, what_.c_str(),
                 elapsed);
    std::fflush(out_);
    return;
  }
  std::fprintf(out_, "%s %lld/%lld (%.1f%%)  %.3g %s/s  elapsed %.1f s  ETA %.1f s\n",
               what_.c_str(), static_cast<long long>(done), static_cast<long long>(total_),
               total_ > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0,
               rate, what_.c_str(), elapsed, eta);
  std::fflush(out_);
}

}  // namespace ts::io
