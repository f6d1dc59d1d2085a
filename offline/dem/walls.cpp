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
    // The first wall (in order) at a point owns it; when that wall is a segment of a surface, every
    // segment of the same surface at the point owns it too (the disc's one contact with the surface
    // is its closest segment, Wall::surface, whichever that is).
    auto resolve = [&](Vec2 p, bool& owns, std::int32_t& vertex) {
      for (std::size_t u = 0; u < w; ++u) {
        const Wall& U = walls[u];
        const bool at1 = close(p, U.p1), at2 = !at1 && close(p, U.p2);
        if (!at1 && !at2) continue;
        vertex = at1 ? U.vertex1 : U.vertex2;
        owns = W.surface > 0 && U.surface == W.surface && (at1 ? U.owns_p1 : U.owns_p2);
        return;
      }
    };
    resolve(W.p1, W.owns_p1, W.vertex1);
    resolve(W.p2, W.owns_p2, W.vertex2);
    if (W.vertex1 < 0) W.vertex1 = next_vertex++;
    if (W.vertex2 < 0) W.vertex2 = next_vertex++;
  }
}

}  // namespace ts::dem
