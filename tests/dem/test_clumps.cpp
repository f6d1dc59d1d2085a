// Rigid clumps: mass properties of the union, rigid-body dynamics, no internal contacts.
#include <catch2/catch.hpp>

#include <cmath>

#include "dem/clumps.hpp"
#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

// Exact union of two equal circles (radius R, centre distance D < 2R), per unit thickness.
// Lens = two circular segments of half-angle a, cos a = D / (2R); segment area
// A_s = R^2 (a - sin a cos a); its centroid lies 4 R sin^3 a / (3 (2a - sin 2a)) from the
// circle centre; its polar moment about the circle centre is
// J_s = R^4 a / 2 - (d^4 / 2)(tan a + tan^3 a / 3), d = R cos a (integrating r^3 dr dtheta over
// the segment). Union = two discs minus the lens (inclusion-exclusion).
void lens_union(double R, double D, double& area, double& polar_about_mid) {
  const double a = std::acos(D / (2 * R));
  const double d = R * std::cos(a);
  const double As = R * R * (a - std::sin(a) * std::cos(a));
  const double xs = 4 * R * std::pow(std::sin(a), 3) / (3 * (2 * a - std::sin(2 * a)));
  const double Js = R * R * R * R * a / 2 -
                    0.5 * std::pow(d, 4) * (std::tan(a) + std::pow(std::tan(a), 3) / 3);
  // The midpoint lies at distance D/2 = d from each circle centre, on the segment's axis.
  const double Js_mid = Js - 2 * d * As * xs + As * d * d;
  area = 2 * M_PI * R * R - 2 * As;
  polar_about_mid = 2 * (M_PI * std::pow(R, 4) / 2 + M_PI * R * R * d * d) - 2 * Js_mid;
}

}  // namespace

TEST_CASE("two-disc clump: mass and inertia equal the lens formula", "[dem][clumps]") {
  // PFC 5 computes clump mass properties over the union to 1 %; our quadtree does better.
  for (double D : {0.005, 0.01, 0.015}) {
    const double R = 0.01;
    double area, polar;
    lens_union(R, D, area, polar);
    const dem::AreaProperties p = dem::union_properties({{0.0, 0.0, R}, {D, 0.0, R}});
    CHECK(p.area == Approx(area).epsilon(1e-3));
    CHECK(p.cx == Approx(D / 2).epsilon(1e-3));
    CHECK(std::fabs(p.cy) < 1e-3 * R);
    CHECK(p.polar == Approx(polar).epsilon(1e-2));
  }
  // Separate discs: the sum of the parts (parallel-axis theorem).
  const dem::AreaProperties q = dem::union_properties({{0.0, 0.0, 0.01}, {0.03, 0.0, 0.01}});
  const double a1 = M_PI * 1e-4;
  CHECK(q.area == Approx(2 * a1).epsilon(1e-3));
  CHECK(q.polar == Approx(2 * (a1 * 1e-4 / 2 + a1 * 0.015 * 0.015)).epsilon(1e-2));
}

TEST_CASE("clump in the world: union mass, omega-dot = M / I under a torque", "[dem][clumps]") {
  dem::World w;
  const double R = 0.01, D = 0.01, rho = 2700;
  auto mat = add_material(w, rho, 1e6, 1e6, 0.5);
  add_disc(w, 0.0, 0.0, R, mat);
  add_disc(w, D, 0.0, R, mat);
  w.clumps.add(1, {0, 1});
  const double torque = 0.02;
  w.discs.ext_m[0] = torque;  // a couple on one member acts on the whole body
  w.settings.dt = 1e-5;
  w.initialize();
  double area, polar;
  lens_union(R, D, area, polar);
  CHECK(w.clumps.mass[0] == Approx(rho * area).epsilon(1e-3));
  CHECK(w.clumps.inertia[0] == Approx(rho * polar).epsilon(1e-2));
  CHECK(w.active_contacts() == 0);  // overlapping members do not touch
  w.run(1000);
  // Constant torque from rest: omega = M t / I, exact for leapfrog; the stored spin is the
  // half-step value, at t - dt/2.
  CHECK(w.clumps.omega[0] ==
        Approx(torque * (w.time() - 0.5 * w.dt()) / w.clumps.inertia[0]).epsilon(1e-9));
  // Members rotate rigidly about the centroid.
  const std::size_t a = at(w, 0), b = at(w, 1);
  CHECK(std::hypot(w.discs.x[b] - w.discs.x[a], w.discs.y[b] - w.discs.y[a]) ==
        Approx(D).epsilon(1e-12));
  CHECK(w.discs.omega[a] == w.clumps.omega[0]);
}

TEST_CASE("a clump resting on a wall: the wall carries the union's weight", "[dem][clumps]") {
  // Member forces are summed to the body: the static reaction equals rho g A_union, which is
  // less than the members' summed weight (the overlap is counted once).
  dem::World w;
  const double R = 0.01, D = 0.012, rho = 2700, g = 9.81;
  auto mat = add_material(w, rho, 1e6, 1e6, 0.5);
  add_wall(w, {-0.1, 0.0}, {0.1, 0.0}, 1e6, 1e6, 0.5);
  add_disc(w, 0.0, R + 0.002, R, mat);
  add_disc(w, D, R + 0.002, R, mat);
  w.clumps.add(1, {0, 1});
  w.settings.gravity = {0.0, -g};
  w.settings.local_damping = 0.7;
  w.initialize();
  w.run(40000);
  double area, polar;
  lens_union(R, D, area, polar);
  CHECK(-w.walls[0].force.y == Approx(rho * area * g).epsilon(1e-4));
  CHECK(-w.walls[0].force.y < 2 * rho * M_PI * R * R * g * 0.99);
  // Lies flat: both members touch the wall.
  CHECK(w.walls[0].contacts == 2);
}

namespace {

// Total linear and angular momentum (about the origin) of free discs and clumps, from the
// synchronous velocities (World::sync_velocity / clump_sync_velocity).
struct Momentum {
  double px = 0.0, py = 0.0, L = 0.0;
};
Momentum momentum(const dem::World& w) {
  Momentum m;
  for (std::size_t i = 0; i < w.discs.size(); ++i) {
    if (w.discs.fixed[i] != 0) continue;
    double vx, vy, om;
    w.sync_velocity(i, vx, vy, om);
    const double mi = w.discs.mass[i];
    m.px += mi * vx;
    m.py += mi * vy;
    m.L += mi * (w.discs.x[i] * vy - w.discs.y[i] * vx) + w.discs.inertia[i] * om;
  }
  for (std::size_t c = 0; c < w.clumps.size(); ++c) {
    double vx, vy, om;
    w.clump_sync_velocity(c, vx, vy, om);
    const double M = w.clumps.mass[c];
    m.px += M * vx;
    m.py += M * vy;
    m.L += M * (w.clumps.x[c] * vy - w.clumps.y[c] * vx) + w.clumps.inertia[c] * om;
  }
  return m;
}

// A spinning three-disc clump and a free disc that strikes it off-centre, with friction: the
// contact force acts at the contact point on both bodies, so with consistent lever arms total
// linear and angular momentum are conserved by leapfrog to round-off (the torque about the
// origin of each pair's forces is x_c x F - x_c x F = 0 at every step).
struct Impact {
  dem::World w;
  std::size_t striker = 0;
};
Impact impact_scene() {
  Impact s;
  auto mat = add_material(s.w, 2700, 1e6, 1e6, 0.6);
  const double R = 0.01;
  add_disc(s.w, 0.0, 0.0, R, mat);
  add_disc(s.w, 2 * R, 0.0, R, mat);  // members touch: the union is the three discs
  add_disc(s.w, R, std::sqrt(3.0) * R, R, mat);
  s.w.clumps.add(1, {0, 1, 2});
  s.w.clumps.omega[0] = 8.0;
  s.w.clumps.vx[0] = 0.05;
  s.striker = add_disc(s.w, 0.06, 0.012, 0.008, mat, -0.8, 0.0);
  s.w.settings.dt = 2e-6;
  return s;
}

}  // namespace

TEST_CASE("a disc striking a spinning clump conserves linear and angular momentum", "[dem][clumps]") {
  Impact s = impact_scene();
  dem::World& w = s.w;
  w.initialize();
  const Momentum m0 = momentum(w);
  // Scales: the striker's momentum m v and its moment m v r about the origin.
  const double p_scale = w.discs.mass[at(w, 3)] * 0.8;
  const double L_scale = p_scale * 0.06;
  double worst_p = 0.0, worst_L = 0.0, impulse = 0.0;
  bool touched = false;
  for (int k = 0; k < 60000; ++k) {
    w.step();
    touched = touched || w.active_contacts() > 0;
    impulse += w.dt() * std::hypot(w.clumps.fx[0], w.clumps.fy[0]);
    const Momentum m = momentum(w);
    worst_p = std::max({worst_p, std::fabs(m.px - m0.px), std::fabs(m.py - m0.py)});
    worst_L = std::max(worst_L, std::fabs(m.L - m0.L));
  }
  REQUIRE(touched);
  REQUIRE(impulse > 0.5 * p_scale);  // the collision happened and exchanged momentum
  // Round-off: 60,000 steps of sums of O(1) relative terms, ~1e-16 each.
  CHECK(worst_p < 1e-11 * p_scale);
  CHECK(worst_L < 1e-11 * L_scale);
}

TEST_CASE("clump members report the synchronous rigid-body velocity of their clump", "[dem][clumps]") {
  // Members touch without overlapping, so the member masses add up to the union's and
  // sum m_i v_i = M v_G (up to the quadtree's area error, measured below). A half-step member
  // velocity is off by dt F / (2 m) during contact.
  Impact s = impact_scene();
  dem::World& w = s.w;
  w.initialize();
  // The union's quadtree mass and centroid differ slightly from the members' sums: the
  // geometric part of the difference, |sum m_i - M| |v_G| + |omega| |sum m_i (x_i - x_G)|,
  // is the tolerance (evaluated each step), far below the half-step error.
  double msum = 0.0;
  for (int k = 0; k < 3; ++k) msum += w.discs.mass[at(w, k)];
  REQUIRE(std::fabs(msum / w.clumps.mass[0] - 1.0) < 1e-3);
  double worst = 0.0, half_step_error = 0.0;
  int in_contact = 0;
  for (int k = 0; k < 60000; ++k) {
    w.step();
    if (w.active_contacts() == 0) continue;
    ++in_contact;
    double px = 0.0, py = 0.0, hx = 0.0, hy = 0.0;
    for (int t = 0; t < 3; ++t) {
      const std::size_t i = at(w, t);
      double vx, vy, om;
      w.sync_velocity(i, vx, vy, om);
      px += w.discs.mass[i] * vx;
      py += w.discs.mass[i] * vy;
      hx += w.discs.mass[i] * w.discs.vx[i];
      hy += w.discs.mass[i] * w.discs.vy[i];
    }
    double vx, vy, om;
    w.clump_sync_velocity(0, vx, vy, om);
    const double Px = w.clumps.mass[0] * vx, Py = w.clumps.mass[0] * vy;
    double sx = 0.0, sy = 0.0;
    for (int t = 0; t < 3; ++t) {
      const std::size_t i = at(w, t);
      sx += w.discs.mass[i] * (w.discs.x[i] - w.clumps.x[0]);
      sy += w.discs.mass[i] * (w.discs.y[i] - w.clumps.y[0]);
    }
    const double geometric = std::fabs(msum - w.clumps.mass[0]) * std::hypot(vx, vy) + std::fabs(om) * std::hypot(sx, sy);
    const double scale = std::hypot(Px, Py);
    worst = std::max(worst, (std::hypot(px - Px, py - Py) - geometric) / scale);
    half_step_error = std::max(half_step_error, (std::hypot(hx - Px, hy - Py) - geometric) / scale);
  }
  REQUIRE(in_contact > 10);
  CHECK(worst < 1e-12);             // beyond the geometric part: round-off
  CHECK(half_step_error > 1e-4);    // the half-step values are off by dt F / 2 (the test can fail)
}

TEST_CASE("external loads on a clump: motion F/M and the ledger books their work", "[dem][clumps][energy]") {
  // A free clump pushed from rest by a constant force on the body and a couple on a member:
  // a = F/M, omega-dot = M/I, both exact for leapfrog; kinetic energy = boundary work to O(dt^2).
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  add_disc(w, 0.0, 0.0, 0.01, mat);
  add_disc(w, 0.012, 0.0, 0.01, mat);
  w.clumps.add(1, {0, 1});
  dem::BodyLoad push;
  push.clump = 0;
  push.fx = 3.0;
  w.loads.push_back(push);
  dem::BodyLoad twist;
  twist.disc_tag = 1;
  twist.moment = 0.01;
  w.loads.push_back(twist);
  w.settings.dt = 1e-5;
  w.initialize();
  const double x0 = w.clumps.x[0];
  w.run(2000);
  const double t = w.time();
  CHECK(w.clumps.x[0] - x0 == Approx(0.5 * 3.0 / w.clumps.mass[0] * t * t).epsilon(1e-9));
  // A member couple is a couple on the body; the members have no contacts.
  CHECK(w.clumps.omega[0] == Approx(0.01 / w.clumps.inertia[0] * (t - 0.5 * w.dt())).epsilon(1e-9));
  const dem::EnergyLedger e = w.energy();
  CHECK(e.boundary_work > 0.0);
  // Constant loads from rest: the work over each step's displacement equals leapfrog's kinetic
  // energy exactly; round-off only.
  CHECK(std::fabs(e.balance()) < 1e-9 * e.kinetic);
}
