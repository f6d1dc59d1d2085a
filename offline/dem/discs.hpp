// Disc state in structure-of-arrays form: every hot loop streams the arrays it needs and
// nothing else. Discs are 1 m thick (plane strain): mass = rho pi r^2, inertia = m r^2 / 2.
#pragma once

#include <cstdint>
#include <vector>

namespace ts::dem {

inline constexpr std::uint8_t kLostDisc = 3;  // Discs::fixed of a disc retired by World's domain

struct Discs {
  // Kinematics. Velocities are stored at half steps (leapfrog): v^{n-1/2} between steps.
  std::vector<double> x, y, vx, vy, omega, theta;
  // Resultants of the last force evaluation (contacts only; gravity is added in the
  // integrator).
  std::vector<double> fx, fy, moment;
  // Properties. `mass`/`inertia` are the physical values; inv_* may carry mass scaling.
  std::vector<double> radius, mass, inertia, inv_mass, inv_inertia;
  std::vector<std::int32_t> material;
  // 0: free; 1: fixed (velocity and spin prescribed, forces not integrated); 2: member of a
  // rigid clump (moved by the clump); 3 (kLostDisc): lost, retired where it left the world's
  // domain (SolverSettings::domain): at rest, in no contact, out of the ledger.
  std::vector<std::uint8_t> fixed;
  // Degrees of freedom of a free disc (fixed == 0) whose velocity is prescribed (a
  // VelocityDrive sets it every step): bit 0 x, bit 1 y, bit 2 rotation; the others stay free.
  std::vector<std::uint8_t> prescribed;
  std::vector<std::int32_t> clump;  // clump index, -1 = none
  std::vector<std::int64_t> id;     // user id from the scene
  std::vector<std::int32_t> tag;    // creation index; survives reordering
  std::vector<std::int64_t> grain;  // grain (cluster or clump) id for output; -1 = none
  // Reference positions at the last neighbour-list build (displacement criterion).
  std::vector<double> x_build, y_build;
  // The disc's own reach beyond the skin (m) at the last build (SolverSettings::adaptive_skin):
  // its pairs are listed to a gap of skin + its extra + the partner's, and it may move its
  // extra further before a rebuild. 0 for most discs.
  std::vector<double> skin_extra;
  // External loads (N, N m) applied every step on top of contacts and gravity (loading plates,
  // force histories, tip loads); ignored on fixed discs.
  std::vector<double> ext_fx, ext_fy, ext_m;

  std::size_t size() const { return x.size(); }

  std::size_t add(std::int64_t user_id, double px, double py, double r, double m,
                  std::int32_t mat, bool is_fixed) {
    const std::size_t i = size();
    x.push_back(px);
    y.push_back(py);
    vx.push_back(0.0);
    vy.push_back(0.0);
    omega.push_back(0.0);
    theta.push_back(0.0);
    fx.push_back(0.0);
    fy.push_back(0.0);
    moment.push_back(0.0);
    radius.push_back(r);
    mass.push_back(m);
    inertia.push_back(0.5 * m * r * r);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.5 * m * r * r));
    material.push_back(mat);
    fixed.push_back(is_fixed ? 1 : 0);
    prescribed.push_back(0);
    id.push_back(user_id);
    tag.push_back(static_cast<std::int32_t>(i));
    grain.push_back(-1);
    clump.push_back(-1);
    x_build.push_back(px);
    y_build.push_back(py);
    skin_extra.push_back(0.0);
    ext_fx.push_back(0.0);
    ext_fy.push_back(0.0);
    ext_m.push_back(0.0);
    return i;
  }

  // Reorders every array so that new index k holds old index order[k].
  void permute(const std::vector<std::int32_t>& order);
};

}  // namespace ts::dem
