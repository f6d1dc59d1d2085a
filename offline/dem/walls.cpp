#include "dem/walls.hpp"

namespace ts::dem {

void assign_vertex_ownership(std::vector<Wall>& walls, double tolerance) {
  const double tol2 = tolerance * tolerance;
  auto close = [&](Vec2 a, Vec2 b) { Vec2 d = a - b; return dot(d, d) <= tol2; };
  std::int32_t next_vertex = 0;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    Wall& W = walls[w];
    W.owns_p1 = true;
    W.owns_p2 = true;
    W.vertex1 = -1;
    W.vertex2 = -1;
    for (std::size_t u = 0; u < w; ++u) {
      const Wall& U = walls[u];
      // Segments of one surface share their vertices without ownership: a disc's one contact with
      // the surface is its closest segment (Wall::surface), whichever owns the point.
      const bool keep = W.surface > 0 && W.surface == U.surface;
      if (close(W.p1, U.p1)) { W.owns_p1 = W.owns_p1 && keep; W.vertex1 = U.vertex1; }
      if (close(W.p1, U.p2)) { W.owns_p1 = W.owns_p1 && keep; W.vertex1 = U.vertex2; }
      if (close(W.p2, U.p1)) { W.owns_p2 = W.owns_p2 && keep; W.vertex2 = U.vertex1; }
      if (close(W.p2, U.p2)) { W.owns_p2 = W.owns_p2 && keep; W.vertex2 = U.vertex2; }
    }
    if (W.vertex1 < 0) W.vertex1 = next_vertex++;
    if (W.vertex2 < 0) W.vertex2 = next_vertex++;
  }
}

}  // namespace ts::dem
