// Rigid clumps: several (overlapping) discs moving as one rigid body (PFC clump). Mass,
// centroid and inertia are those of the union of the discs (overlaps counted once), integrated
// by quadtree subdivision as PFC 5's "calculate" does; contacts between discs of one clump are
// never formed; member forces and moments are summed to the body, which is integrated with
// leapfrog and local damping on its three degrees of freedom.
#pragma once

#include <cstdint>
#include <vector>

namespace ts::dem {

struct Circle {
  double x, y, r;
};

struct AreaProperties {
  double area = 0.0;       // m^2 (per metre of thickness)
  double cx = 0.0, cy = 0.0;
  double polar = 0.0;      // integral of |x - c|^2 over the area (m^4)
};

// Area, centroid and polar second moment of the union of circles, by quadtree subdivision to
// `depth` levels (cells fully inside one circle are summed exactly; cells cut by a boundary are
// split; at the last level a cell counts by its centre).
AreaProperties union_properties(const std::vector<Circle>& circles, int depth = 11);

struct Clumps {
  std::vector<std::int64_t> id;
  // Body state: centroid position, rotation, half-step velocities; resultants.
  std::vector<double> x, y, theta, vx, vy, omega;
  std::vector<double> fx, fy, moment;
  std::vector<double> mass, inertia;
  // External load on the body (N/m, N m/m), applied every step with gravity and the members'
  // contact forces (a [[load]] on a clump sets it).
  std::vector<double> ext_fx, ext_fy, ext_m;
  // Members (disc tags) in CSR form with their body-frame offsets from the centroid.
  std::vector<std::int32_t> member_start{0};
  std::vector<std::int32_t> member_tag;
  std::vector<double> rx, ry;

  std::size_t size() const { return id.size(); }
  void add(std::int64_t clump_id, const std::vector<std::int32_t>& tags) {
    id.push_back(clump_id);
    x.push_back(0.0);
    y.push_back(0.0);
    theta.push_back(0.0);
    vx.push_back(0.0);
    vy.push_back(0.0);
    omega.push_back(0.0);
    fx.push_back(0.0);
    fy.push_back(0.0);
    moment.push_back(0.0);
    mass.push_back(0.0);
    inertia.push_back(0.0);
    ext_fx.push_back(0.0);
    ext_fy.push_back(0.0);
    ext_m.push_back(0.0);
    member_tag.insert(member_tag.end(), tags.begin(), tags.end());
    rx.resize(member_tag.size(), 0.0);
    ry.resize(member_tag.size(), 0.0);
    member_start.push_back(static_cast<std::int32_t>(member_tag.size()));
  }
};

}  // namespace ts::dem
