#include "track/level_placement.hpp"

#include <cmath>

namespace ts::track {

// Rotates a filled grain about its centroid (the frame origin) by `turn` (rad).
void turn_fill(FilledGrain& f, double turn) {
  const double ca = std::cos(turn), sa = std::sin(turn);
  for (Circle& d : f.discs) {
    const double x = ca * d.x - sa * d.y, y = sa * d.x + ca * d.y;
    d.x = x;
    d.y = y;
  }
}

}  // namespace ts::track
