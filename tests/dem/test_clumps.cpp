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
