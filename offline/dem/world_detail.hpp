// Small helpers shared by the files that implement World (not part of the public interface).
#pragma once

#include <omp.h>

#include <cstddef>

namespace ts::dem::detail {

// part(t, T) on each of `threads` threads of one parallel region; on one thread called directly,
// with no region: libgomp's barriers wake their team with a futex call each even in a team of
// one (about 9 a coupled step with the FE's). Orphaned there, a barrier inside part is a no-op
// and a single runs its block on the one thread, so the arithmetic is the same either way.
template <class Part>
void in_team(int threads, Part&& part) {
  if (threads == 1) {
    part(std::size_t{0}, std::size_t{1});
    return;
  }
#pragma omp parallel num_threads(threads)
  part(static_cast<std::size_t>(omp_get_thread_num()), static_cast<std::size_t>(omp_get_num_threads()));
}

// sign(v) with sign(0) = 0 (PFC), branch-free: velocity signs are random, branches mispredict.
inline double sign_of(double v) {
  return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0);
}

}  // namespace ts::dem::detail
