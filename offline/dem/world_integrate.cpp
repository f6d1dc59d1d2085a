// World: leapfrog integration of discs (structure-of-arrays, vectorized) and of rigid clumps.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dem/clumps.hpp"
#include "dem/world.hpp"
#include "dem/world_detail.hpp"

namespace ts::dem {

using detail::sign_of;


// Leapfrog over discs [begin, end). A member function with local restrict pointers and
// constants, called inside the parallel region: a loop written directly under `omp parallel for`
// sees its captures through a shared struct and reloads them after every store.
template <bool Energy, bool First>
void World::integrate_range(std::size_t begin, std::size_t end, ThreadAcc& acc) {
  constexpr bool energy = Energy;
  constexpr bool first = First;
  const double dt = dt_;
  const double h = First ? 0.5 * dt : dt;  // velocity-Verlet start from v^0
  const double half_dt = 0.5 * dt;
  const double gx = settings.gravity.x, gy = settings.gravity.y;
  const double alpha = settings.local_damping;
  double* __restrict x = discs.x.data();
  double* __restrict y = discs.y.data();
  double* __restrict vx = discs.vx.data();
  double* __restrict vy = discs.vy.data();
  double* __restrict w = discs.omega.data();
  double* __restrict th = discs.theta.data();
  const double* __restrict fx = discs.fx.data();
  const double* __restrict fy = discs.fy.data();
  const double* __restrict mz = discs.moment.data();
  const double* __restrict mass = discs.mass.data();
  const double* __restrict inv_m = discs.inv_mass.data();
  const double* __restrict inv_i = discs.inv_inertia.data();
  const std::uint8_t* __restrict fixed8 = discs.fixed.data();
  const std::uint8_t* __restrict presc8 = discs.prescribed.data();
  std::int32_t* __restrict code = dof_code_.data();
  const double* __restrict xb = discs.x_build.data();
  const double* __restrict yb = discs.y_build.data();
  const double* __restrict plain = plain_.data();
  const double* __restrict ex = discs.ext_fx.data();
  const double* __restrict ey = discs.ext_fy.data();
  const double* __restrict em = discs.ext_m.data();
  double local = 0.0, gravity = 0.0, boundary = 0.0, max_d2 = 0.0;
  std::int64_t bad = 0;
  for (std::size_t i = begin; i < end; ++i) code[i] = std::int32_t{fixed8[i]} | (std::int32_t{presc8[i]} << 8);
  // Branch-free so it vectorizes: a prescribed degree of freedom (a fixed disc's, or one a
  // velocity drive sets) has zero acceleration and its reaction does boundary work. Clump
  // members (fixed = 2) neither accelerate nor move here: integrate_clumps moves them with their
  // body, after taking the body's moment about the centroid from the members' positions at the
  // step's start (the positions the forces were computed at).
#pragma omp simd reduction(+ : local, gravity, boundary, bad) reduction(max : max_d2)
  for (std::size_t i = begin; i < end; ++i) {
    const std::int32_t fi = code[i] & 0xff, pm = code[i] >> 8;
    const double is_free = fi == 0 ? 1.0 : 0.0;
    const double is_fixed = fi == 1 ? 1.0 : 0.0;
    const double moves = (fi == 2 || fi == kLostDisc) ? 0.0 : 1.0;  // a lost disc stays, even if driven
    const double free_x = is_free * ((pm & 1) ? 0.0 : 1.0);
    const double free_y = is_free * ((pm & 2) ? 0.0 : 1.0);
    const double free_w = is_free * ((pm & 4) ? 0.0 : 1.0);
    const double presc_x = is_fixed + is_free - free_x;
    const double presc_y = is_fixed + is_free - free_y;
    const double presc_w = is_fixed + is_free - free_w;
    const double Fx = fx[i] + mass[i] * gx + ex[i];
    const double Fy = fy[i] + mass[i] * gy + ey[i];
    const double M = mz[i] + em[i];
    // Local non-viscous damping (Cundall 1987; PFC): -alpha |F| sign(v) per component.
    const double Fdx = -alpha * std::fabs(Fx) * sign_of(vx[i]);
    const double Fdy = -alpha * std::fabs(Fy) * sign_of(vy[i]);
    const double Fdm = -alpha * std::fabs(M) * sign_of(w[i]);
    const double ax = free_x * (Fx + Fdx) * inv_m[i];
    const double ay = free_y * (Fy + Fdy) * inv_m[i];
    const double aw = free_w * (M + Fdm) * inv_i[i];
    if constexpr (energy) {
      const double sx = first ? vx[i] : vx[i] + half_dt * ax;
      const double sy = first ? vy[i] : vy[i] + half_dt * ay;
      const double sw = first ? w[i] : w[i] + half_dt * aw;
      local -= dt * (free_x * Fdx * sx + free_y * Fdy * sy + free_w * Fdm * sw);
      // Work by prescribed degrees of freedom (minus the work of their reactions), first half of
      // the trapezoid over the move (the second, at the forces after it, in finish_forces); and
      // by external loads on free ones.
      boundary -= 0.5 * dt * (presc_x * fx[i] * vx[i] + presc_y * fy[i] * vy[i] + presc_w * mz[i] * w[i]);
    }
    const double nvx = vx[i] + h * ax, nvy = vy[i] + h * ay, nw = w[i] + h * aw;
    vx[i] = nvx;
    vy[i] = nvy;
    w[i] = nw;
    // Gravity and external loads work over the step's displacement dt v^{n+1/2} (exact for a
    // constant force, as leapfrog's kinetic energy is).
    if constexpr (energy) {
      gravity += dt * mass[i] * (free_x * gx * nvx + free_y * gy * nvy);
      boundary += dt * (free_x * ex[i] * nvx + free_y * ey[i] * nvy + free_w * em[i] * nw);
    }
    const double nx = x[i] + moves * dt * nvx, ny = y[i] + moves * dt * nvy;
    x[i] = nx;
    y[i] = ny;
    th[i] += moves * dt * nw;
    const double ddx = nx - xb[i], ddy = ny - yb[i];
    const double d2 = ddx * ddx + ddy * ddy;
    max_d2 = std::max(max_d2, d2 * plain[i]);  // a disc with an extra reach: finish_integrate
    bad += (d2 < 1e300 && std::fabs(nvx + nvy + nw) < 1e300) ? 0 : 1;
  }
  acc.local += local;
  acc.gravity += gravity;
  acc.boundary += boundary;
  acc.max_disp2 = std::max(acc.max_disp2, max_d2);
  acc.bad = acc.bad || bad > 0;
}

void World::integrate_part(std::size_t t, std::size_t T) {
  const std::size_t n = discs.size();
  const std::size_t b = n * t / T, e = n * (t + 1) / T;
  ThreadAcc& acc = acc_[t];
  acc.local = acc.gravity = acc.boundary = acc.max_disp2 = 0.0;
  acc.bad = false;
  if (settings.track_energy) {
    first_kick_ ? integrate_range<true, true>(b, e, acc) : integrate_range<true, false>(b, e, acc);
  } else {
    first_kick_ ? integrate_range<false, true>(b, e, acc)
                : integrate_range<false, false>(b, e, acc);
  }
}

// Serial part after the integration pass; returns false when the state went non-finite.
bool World::finish_integrate() {
  const double dt = dt_;
  increment_dt_ = dt;  // the positions moved by v dt: the coming force pass integrates that
  double local = 0.0, gravity = 0.0, boundary = 0.0, max_d2 = 0.0;
  bool bad = false;
  if (clumps.size() > 0) integrate_clumps(local, gravity, boundary, max_d2);
  for (const ThreadAcc& a : acc_) {
    local += a.local;
    gravity += a.gravity;
    boundary += a.boundary;
    max_d2 = std::max(max_d2, a.max_disp2);
    bad = bad || a.bad;
  }
  double wall_disp2 = 0.0;
  // The walls' work over this move, first half: the forces of the last pass along the velocities
  // they move with now (the second half, at the forces after the move, in finish_forces). Booking
  // dt F^n . v^(n-1) instead, the power of the last pass, is first order in dt: with a servo's
  // velocity changing every step, and at a stiff wall, the ledger drifts by sum F' dx^2 / 2.
  double wall_work = 0.0;
  if (settings.track_energy) {
    for (Wall& W : walls) {
      const double half = -0.5 * dt * (dot(W.force_p1, W.v1) + dot(W.force_p2, W.v2));
      W.work += half;
      wall_work += half;
    }
  }
  for (Wall& W : walls) {
    W.p1 = W.p1 + dt * W.v1;
    W.p2 = W.p2 + dt * W.v2;
    const Vec2 d1 = W.p1 - W.p1_build, d2 = W.p2 - W.p2_build;
    wall_disp2 = std::max({wall_disp2, dot(d1, d1), dot(d2, d2)});
  }
  if (settings.track_energy) {
    ledger_.local_damping += local;
    ledger_.gravity_work += gravity;
    ledger_.boundary_work += boundary + wall_work;
  }
  max_disp_ = std::sqrt(max_d2);
  for (const std::int32_t g : grown_) {
    const std::size_t k = static_cast<std::size_t>(g);
    const double dx = discs.x[k] - discs.x_build[k], dy = discs.y[k] - discs.y_build[k];
    max_disp_ = std::max(max_disp_, std::sqrt(dx * dx + dy * dy) - discs.skin_extra[k]);
  }
  max_wall_disp_ = std::max(max_wall_disp_, std::sqrt(wall_disp2));
  first_kick_ = false;
  ++step_;
  time_ = time_base_ + static_cast<double>(step_ - step_base_) * dt_;
  return !bad;
}


// ---------------------------------------------------------------------------------------------
// Rigid clumps

void World::setup_clumps() {
  const std::size_t nc = clumps.size();
  for (std::size_t c = 0; c < nc; ++c) {
    std::vector<Circle> circles;
    double density = 0.0;
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::int32_t tag = clumps.member_tag[static_cast<std::size_t>(k)];
      if (tag < 0 || static_cast<std::size_t>(tag) >= discs.size()) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": unknown disc");
      }
      const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(tag)]);
      if (discs.fixed[i] == 1) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": disc " +
                                    std::to_string(discs.id[i]) + " is fixed");
      }
      if (discs.clump[i] >= 0 && discs.clump[i] != static_cast<std::int32_t>(c)) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": disc " +
                                    std::to_string(discs.id[i]) + " is already in another clump");
      }
      discs.clump[i] = static_cast<std::int32_t>(c);
      circles.push_back({discs.x[i], discs.y[i], discs.radius[i]});
      // The members' own density (mass / area), so a per-disc mass given by the scene holds.
      if (density == 0.0) density = discs.mass[i] / (M_PI * discs.radius[i] * discs.radius[i]);
    }
    if (circles.empty()) {
      throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": has no discs");
    }
    // Union of the member discs (overlaps counted once), density of the first member.
    const AreaProperties ap = union_properties(circles);
    clumps.mass[c] = density * ap.area;
    clumps.inertia[c] = density * ap.polar;
    clumps.x[c] = ap.cx;
    clumps.y[c] = ap.cy;
    clumps.theta[c] = 0.0;
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::size_t ku = static_cast<std::size_t>(k);
      const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(clumps.member_tag[ku])]);
      clumps.rx[ku] = discs.x[i] - ap.cx;
      clumps.ry[ku] = discs.y[i] - ap.cy;
      discs.fixed[i] = 2;
      discs.grain[i] = clumps.id[c];
      discs.inv_mass[i] = 1.0 / clumps.mass[c];  // dashpots see the body's mass
      discs.inv_inertia[i] = 1.0 / clumps.inertia[c];
    }
    place_members(c);
  }
}

// Member positions and velocities from the body: x = x_G + R(theta) r, v = v_G + omega z x (x - x_G).
void World::place_members(std::size_t c) {
  const double ct = std::cos(clumps.theta[c]), st = std::sin(clumps.theta[c]);
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t ku = static_cast<std::size_t>(k);
    const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(clumps.member_tag[ku])]);
    const double ox = ct * clumps.rx[ku] - st * clumps.ry[ku];
    const double oy = st * clumps.rx[ku] + ct * clumps.ry[ku];
    discs.x[i] = clumps.x[c] + ox;
    discs.y[i] = clumps.y[c] + oy;
    discs.vx[i] = clumps.vx[c] - clumps.omega[c] * oy;
    discs.vy[i] = clumps.vy[c] + clumps.omega[c] * ox;
    discs.omega[i] = clumps.omega[c];
    discs.theta[i] = clumps.theta[c];
  }
}

// Resultant force (with gravity and external loads) and moment about the centroid.
void World::clump_resultant(std::size_t c, double& Fx, double& Fy, double& M) const {
  Fx = clumps.mass[c] * settings.gravity.x + clumps.ext_fx[c];
  Fy = clumps.mass[c] * settings.gravity.y + clumps.ext_fy[c];
  M = clumps.ext_m[c];
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t i = static_cast<std::size_t>(
        index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
    const double fx = discs.fx[i] + discs.ext_fx[i], fy = discs.fy[i] + discs.ext_fy[i];
    Fx += fx;
    Fy += fy;
    M += discs.moment[i] + discs.ext_m[i] + (discs.x[i] - clumps.x[c]) * fy -
         (discs.y[i] - clumps.y[c]) * fx;
  }
}

// External loads on clump c (on the body and on its members) as a resultant about the centroid.
void World::clump_external(std::size_t c, double& Fx, double& Fy, double& M) const {
  Fx = clumps.ext_fx[c];
  Fy = clumps.ext_fy[c];
  M = clumps.ext_m[c];
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t i = static_cast<std::size_t>(
        index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
    Fx += discs.ext_fx[i];
    Fy += discs.ext_fy[i];
    M += discs.ext_m[i] + (discs.x[i] - clumps.x[c]) * discs.ext_fy[i] - (discs.y[i] - clumps.y[c]) * discs.ext_fx[i];
  }
}

// Leapfrog of the clumps' three degrees of freedom. The members have not moved yet
// (integrate_range leaves them), so the moment is taken with the lever arms of the positions the
// forces were computed at; then the members are placed from the moved body.
void World::integrate_clumps(double& local, double& gravity, double& boundary, double& max_d2) {
  const double dt = dt_, h = first_kick_ ? 0.5 * dt : dt;
  const double alpha = settings.local_damping;
  const bool energy = settings.track_energy;
  for (std::size_t c = 0; c < clumps.size(); ++c) {
    double Fx, Fy, M;
    clump_resultant(c, Fx, Fy, M);
    clumps.fx[c] = Fx;
    clumps.fy[c] = Fy;
    clumps.moment[c] = M;
    const double Fdx = -alpha * std::fabs(Fx) * sign_of(clumps.vx[c]);
    const double Fdy = -alpha * std::fabs(Fy) * sign_of(clumps.vy[c]);
    const double Fdm = -alpha * std::fabs(M) * sign_of(clumps.omega[c]);
    const double ax = (Fx + Fdx) / clumps.mass[c], ay = (Fy + Fdy) / clumps.mass[c];
    const double aw = (M + Fdm) / clumps.inertia[c];
    if (energy) {
      const double sx = first_kick_ ? clumps.vx[c] : clumps.vx[c] + 0.5 * dt * ax;
      const double sy = first_kick_ ? clumps.vy[c] : clumps.vy[c] + 0.5 * dt * ay;
      const double sw = first_kick_ ? clumps.omega[c] : clumps.omega[c] + 0.5 * dt * aw;
      local -= dt * (Fdx * sx + Fdy * sy + Fdm * sw);
    }
    clumps.vx[c] += h * ax;
    clumps.vy[c] += h * ay;
    clumps.omega[c] += h * aw;
    if (energy) {  // over the step's displacement, as on free discs
      gravity += dt * clumps.mass[c] *
                 (settings.gravity.x * clumps.vx[c] + settings.gravity.y * clumps.vy[c]);
      double Ex, Ey, Em;
      clump_external(c, Ex, Ey, Em);
      boundary += dt * (Ex * clumps.vx[c] + Ey * clumps.vy[c] + Em * clumps.omega[c]);
    }
    clumps.x[c] += dt * clumps.vx[c];
    clumps.y[c] += dt * clumps.vy[c];
    clumps.theta[c] += dt * clumps.omega[c];
    place_members(c);
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::size_t i = static_cast<std::size_t>(
          index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
      const double ddx = discs.x[i] - discs.x_build[i], ddy = discs.y[i] - discs.y_build[i];
      max_d2 = std::max(max_d2, ddx * ddx + ddy * ddy);
    }
  }
}


}  // namespace ts::dem
