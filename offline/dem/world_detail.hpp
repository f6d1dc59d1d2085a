// Small helpers shared by the files that implement World (not part of the public interface).
#pragma once

namespace ts::dem::detail {

// sign(v) with sign(0) = 0 (PFC), branch-free: velocity signs are random, branches mispredict.
inline double sign_of(double v) {
  return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0);
}

}  // namespace ts::dem::detail
