// Small builders for DEM test scenes.
#pragma once

#include <cmath>

#include "dem/world.hpp"

namespace ts::test {

inline dem::Material material(double density, double kn, double ks, double friction, double zn = 0.0,
                              double zs = 0.0) {
  dem::Material m;
  m.density = density;
  m.kn = kn;
  m.ks = ks;
  m.friction = friction;
  m.normal_damping_ratio = zn;
  m.shear_damping_ratio = zs;
  return m;
}

inline std::int32_t add_material(dem::World& w, double density, double kn, double ks,
                                 double friction, double zn = 0.0, double zs = 0.0) {
  dem::Material m = material(density, kn, ks, friction, zn, zs);
  m.name = "m" + std::to_string(w.materials.size());
  w.materials.push_back(m);
  return static_cast<std::int32_t>(w.materials.size() - 1);
}

inline std::size_t add_disc(dem::World& w, double x, double y, double r, std::int32_t mat,
                            double vx = 0.0, double vy = 0.0, bool fixed = false) {
  const double m = w.materials[static_cast<std::size_t>(mat)].density * M_PI * r * r;
  const std::size_t i = w.discs.add(static_cast<std::int64_t>(w.discs.size() + 1), x, y, r, m,
                                    mat, fixed);
  w.discs.vx[i] = vx;
  w.discs.vy[i] = vy;
  return i;
}

inline void add_wall(dem::World& w, dem::Vec2 a, dem::Vec2 b, double kn, double ks, double mu) {
  dem::Wall wall;
  wall.id = static_cast<std::int64_t>(w.walls.size() + 1);
  wall.p1 = a;
  wall.p2 = b;
  wall.kn = kn;
  wall.ks = ks;
  wall.friction = mu;
  w.walls.push_back(wall);
}

// Index of the disc created with tag t (creation order), after any reordering.
inline std::size_t at(const dem::World& w, int t) { return w.index_of_tag(t); }

}  // namespace ts::test
