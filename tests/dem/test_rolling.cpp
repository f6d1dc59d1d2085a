// Rolling resistance (contact_rolling.hpp; Ai, Chen, Rotter & Ooi 2011, Powder Technol.
// 206:269, EPSD model) against closed forms: a law tester that drives the law along a
// prescribed rotation path without a World (Woo's LawTester), the torque limit mu_r R* F_n in a
// World, and the stopping distance of a disc rolling on a plane.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "dem/contact_linear.hpp"
#include "dem/contact_rolling.hpp"
#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

// Drives a contact law's history along a prescribed path: each step gives the relative spin
// (rolling) or tangential velocity (shear) and the normal force, and records what the law
// returns. No bodies, no integrator: the law alone.
struct PathPoint {
  double moment = 0.0, work = 0.0;
};

std::vector<PathPoint> drive_rolling(double kr, double mu_r, double reff, double fn, const std::vector<double>& spin,
                                     double dt) {
  std::vector<PathPoint> out;
  double mr = 0.0;
  for (double s : spin) {
    PathPoint p;
    p.work = dem::RollingLaw::apply(kr, mu_r, reff, true, fn, s, dt, mr);
    p.moment = mr;
    out.push_back(p);
  }
  return out;
}

}  // namespace

TEST_CASE("rolling law tester: elastic slope k_r, plateau mu_r R* F_n, unloading, dissipation", "[dem][rolling]") {
  // Rotate forward by theta_1 = 3 M_max / k_r, then back by 2 theta_1. Expected (EPSD):
  // M = -k_r theta until |M| = M_max (at theta = M_max / k_r), plateau -M_max; on reversal the
  // moment unloads with slope k_r to +M_max and plateaus again. Dissipation = M_max times the
  // plastic rotation: forward 2 M_max/k_r, backward (2 theta_1 - 2 M_max/k_r).
  const double kn = 1e7, mu_r = 0.1, reff = 0.005, fn = 50.0;
  const double kr = dem::RollingLaw::stiffness(2.25, kn, mu_r, reff);
  CHECK(kr == Approx(2.25 * kn * mu_r * mu_r * reff * reff).epsilon(1e-15));
  const double M_max = mu_r * reff * fn;
  const double theta1 = 3.0 * M_max / kr, dt = 1e-3;
  const int n = 3000;
  std::vector<double> spin;
  for (int k = 0; k < n; ++k) spin.push_back(theta1 / (n * dt));
  for (int k = 0; k < 2 * n; ++k) spin.push_back(-theta1 / (n * dt));
  const auto path = drive_rolling(kr, mu_r, reff, fn, spin, dt);
  double theta = 0.0, worst = 0.0, work = 0.0;
  for (std::size_t k = 0; k < path.size(); ++k) {
    theta += spin[k] * dt;
    double expected;
    if (k < static_cast<std::size_t>(n)) {
      expected = std::max(-kr * theta, -M_max);
    } else {
      expected = std::min(-M_max + kr * (theta1 - theta), M_max);
    }
    worst = std::max(worst, std::fabs(path[k].moment - expected));
    work += path[k].work;
  }
  CHECK(worst < 1e-12 * M_max);
  const double plastic = 2.0 * M_max / kr + (2.0 * theta1 - 2.0 * M_max / kr);
  // Trapezoidal booking: exact on the plateaus; the step that enters a plateau books half a
  // step's rotation by the trapezoid: tolerance 2 steps of rotation out of ~4000 plastic ones.
  CHECK(work == Approx(M_max * plastic).epsilon(1e-3));
  CHECK(path.back().moment == Approx(M_max).epsilon(1e-12));
}

TEST_CASE("rolling law: no contact releases the moment; mu_r = 0 is no resistance", "[dem][rolling]") {
  double mr = 0.3;
  dem::RollingLaw::apply(1e3, 0.1, 0.01, false, 0.0, 1.0, 1e-3, mr);
  CHECK(mr == 0.0);
  mr = 0.0;
  dem::RollingLaw::apply(dem::RollingLaw::stiffness(2.25, 1e7, 0.0, 0.01), 0.0, 0.01, true, 100.0, 5.0, 1e-3, mr);
  CHECK(mr == 0.0);
}

TEST_CASE("a disc spun on a plane dissipates mu_r R F_n per radian", "[dem][rolling]") {
  // A disc resting on a wall under gravity, its x and rotation driven (spin omega in place):
  // once the rolling spring is mobilised the moment is the limit mu_r R m g, so the ledger's
  // rolling dissipation grows at mu_r R m g omega. Measured over T after the first 0.1 s.
  dem::World w;
  const double R = 0.01, rho = 2700, mu_r = 0.05, g = 9.81, omega = 3.0;
  auto mat = add_material(w, rho, 1e7, 1e7, 0.5);
  w.materials[static_cast<std::size_t>(mat)].rolling_friction = mu_r;
  const double m = rho * M_PI * R * R;
  const double delta = m * g / 1e7;  // static overlap
  add_disc(w, 0.0, R - delta, R, mat);
  add_wall(w, {-1.0, 0.0}, {1.0, 0.0}, 1e7, 1e7, 0.5);
  w.settings.gravity = {0.0, -g};
  w.settings.dt = 1e-5;
  dem::VelocityDrive spin;
  spin.disc_tag = 0;
  spin.dofs = dem::VelocityDrive::X | dem::VelocityDrive::Rotation;
  spin.omega = omega;
  w.drives.push_back(spin);
  // The normal bounce must die out: a normal dashpot on the wall contact.
  w.walls[0].normal_damping_ratio = 0.7;
  w.initialize();
  w.run(10000);
  const double r0 = w.energy().rolling, t0 = w.time();
  w.run(20000);
  const double rate = (w.energy().rolling - r0) / (w.time() - t0);
  // The contact radius lever is R - delta/2 for shear; the rolling limit uses R* = R against a
  // wall and F_n = m g at rest (the dashpot has damped the bounce: F_n within 1e-4 of m g).
  CHECK(rate == Approx(mu_r * R * m * g * omega).epsilon(1e-3));
}

TEST_CASE("a disc rolling on a plane stops at 3 v0^2 / (4 mu_r g)", "[dem][rolling]") {
  // Rolling without slip (mu = 0.9 carries the decelerating force), kinetic energy
  // (1/2) m v^2 + (1/2) I omega^2 = (3/4) m v0^2 for I = m R^2 / 2, removed by the rolling
  // moment mu_r R m g over the rotation d / R: d = 3 v0^2 / (4 mu_r g). The elastic rolling
  // spring's rotation at the limit, mu_r R m g / k_r, is ~1e-5 of d: tolerance 1 %.
  dem::World w;
  const double R = 0.01, rho = 2700, mu_r = 0.05, g = 9.81, v0 = 0.2;
  auto mat = add_material(w, rho, 1e7, 1e7, 0.9);
  w.materials[static_cast<std::size_t>(mat)].rolling_friction = mu_r;
  const double m = rho * M_PI * R * R;
  add_disc(w, 0.0, R - m * g / 1e7, R, mat, v0, 0.0);
  w.discs.omega[0] = -v0 / R;
  add_wall(w, {-1.0, 0.0}, {2.0, 0.0}, 1e7, 1e7, 0.9);
  w.walls[0].normal_damping_ratio = 0.7;
  w.settings.gravity = {0.0, -g};
  w.settings.dt = 1e-5;
  w.initialize();
  double x_max = 0.0;
  const double expected = 3.0 * v0 * v0 / (4.0 * mu_r * g);
  while (w.time() < 2.0 * expected / v0 + 0.1) {
    w.step();
    x_max = std::max(x_max, w.discs.x[0]);
  }
  CHECK(x_max == Approx(expected).epsilon(1e-2));
  // It stays: after stopping it rocks on the (undamped) rolling spring, back by at most twice
  // the spring's rotation at the limit, 2 R M_max / k_r.
  const double back = 2.0 * R * mu_r * R * m * g / dem::RollingLaw::stiffness(2.25, 1e7, mu_r, R);
  CHECK(x_max - w.discs.x[0] < 2.0 * back);
}

TEST_CASE("rolling resistance keeps the energy ledger closed", "[dem][rolling][energy]") {
  // Discs rolling and colliding on a floor with rolling resistance, friction and no dashpots:
  // kinetic + strain (incl. M_r^2 / 2 k_r) + friction + rolling = gravity work + initial, to the
  // ledger's O(dt^2) (as the other energy tests).
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  w.materials[static_cast<std::size_t>(mat)].rolling_friction = 0.1;
  add_wall(w, {-0.5, 0.0}, {0.5, 0.0}, 1e6, 1e6, 0.5);
  for (int k = 0; k < 6; ++k) {
    add_disc(w, -0.1 + 0.04 * k, 0.012 + 0.005 * (k % 2), 0.01, mat, k % 2 ? -0.3 : 0.3, 0.0);
  }
  w.settings.gravity = {0.0, -9.81};
  w.settings.dt = 2e-6;
  w.initialize();
  w.run(100000);
  const dem::EnergyLedger e = w.energy();
  REQUIRE(e.rolling > 1e-3 * e.scale());  // rolling resistance did dissipate
  CHECK(std::fabs(e.balance()) < 2e-3 * e.scale());
}
