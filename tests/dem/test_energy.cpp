// The energy ledger closes, and an elastic frictionless gas conserves energy to O(dt^2).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

// Elastic frictionless gas in a periodic cell. Returns the total variation of the energy
// sum_n |E_n - E_{n-1}| / E0: every contact adds its O(dt^2) leapfrog energy oscillation, so this
// averages over hundreds of collisions, where the plain |E - E0| is a random walk of signed
// per-collision residuals and too noisy to show the order.
double gas_energy_drift(double dt, double duration) {
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 0.0, 0.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 12;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      add_disc(w, 0.01 + 0.02 * a, 0.01 + 0.02 * b, 0.008 * (1 + 0.15 * u(rng)), mat, u(rng),
               u(rng));
    }
  }
  w.cell.px = w.cell.py = true;
  w.cell.xhi = w.cell.yhi = 0.02 * n;
  w.settings.dt = dt;
  w.initialize();
  const double e0 = w.energy().kinetic + w.energy().strain;
  double tv = 0.0, last = e0;
  const auto steps = static_cast<std::int64_t>(std::llround(duration / dt));
  for (std::int64_t s = 0; s < steps; ++s) {
    w.step();
    const dem::EnergyLedger e = w.energy();
    tv += std::fabs(e.kinetic + e.strain - last);
    last = e.kinetic + e.strain;
  }
  return tv / e0;
}

}  // namespace

TEST_CASE("elastic frictionless gas conserves energy to O(dt^2)", "[dem][energy]") {
  // m = 2700 pi 0.008^2 ~ 0.54 kg, k = 1e6 N/m: omega = sqrt(k/m*) ~ 1.9e3 rad/s.
  const double dt = 2e-5;
  const double e1 = gas_energy_drift(dt, 0.05);
  const double e2 = gas_energy_drift(dt / 2, 0.05);
  INFO("energy variation at dt: " << e1 << ", at dt/2: " << e2);
  // Leapfrog is second order: each contact's energy oscillates by ~ (omega dt)^2 / 8 ~ 2e-4 of
  // its share; ~ 100 collisions per 0.05 s at this density.
  CHECK(e1 < 1e-2);
  // Halving dt divides the energy error by 4 (second order); measured 3.6-3.7 here, the
  // residual being the O(dt^3) part. A first-order scheme would give 2.
  CHECK(e1 / e2 > 3.2);
  CHECK(e1 / e2 < 4.8);
}

TEST_CASE("energy ledger closes with friction, dashpots, local damping, gravity and a moving wall",
          "[dem][energy]") {
  // kinetic + strain + dissipation - work(gravity) - work(boundaries) = E0. Slip and dashpot
  // dissipation are trapezoidal works over each step's increment, which is what leapfrog puts
  // into kinetic energy, and walls work by the trapezoidal rule over each move, so the ledger is
  // second order in dt/t_c (the next test shows the order at a driven wall). Here t_c ~ 65 steps
  // (m ~ 0.7 kg, k = 2e6 N/m, dt = 2e-5 s); measured 1.2e-4. Tolerance 1e-3 of the largest term.
  dem::World w;
  auto mat = add_material(w, 2700, 2e6, 2e6, 0.4, 0.1, 0.1);
  add_wall(w, {-0.06, 0}, {0.06, 0}, 2e6, 2e6, 0.4);
  add_wall(w, {0.06, 0}, {0.06, 0.4}, 2e6, 2e6, 0.4);
  add_wall(w, {-0.06, 0.4}, {-0.06, 0}, 2e6, 2e6, 0.4);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    add_disc(w, -0.04 + 0.027 * (k % 4), 0.02 + 0.022 * (k / 4), 0.009 + 0.002 * u(rng), mat,
             0.3 * u(rng), 0.3 * u(rng));
  }
  // A piston wall, parked above the packing while it settles, then driven down into it at
  // constant speed: it does work on the packing.
  add_wall(w, {-0.06, 0.39}, {0.06, 0.39}, 2e6, 2e6, 0.4);
  w.settings.gravity = {0.0, -9.81};
  w.settings.local_damping = 0.2;
  w.settings.dt = 2e-5;
  w.initialize();
  w.run(25000);  // 0.5 s: settle under gravity
  double top = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) {
    top = std::max(top, w.discs.y[i] + w.discs.radius[i]);
  }
  const dem::Vec2 v{0.0, -0.02};
  w.set_wall_nodes(3, {-0.06, top + 0.001}, {0.06, top + 0.001}, v, v);
  w.run(15000);  // 0.3 s: 6 mm of travel, about 5 mm into the packing
  w.set_wall_nodes(3, w.walls[3].p1, w.walls[3].p2, {}, {});
  w.run(50000);  // hold and settle
  const dem::EnergyLedger e = w.energy();
  INFO("kinetic " << e.kinetic << " strain " << e.strain << " friction " << e.friction
                  << " viscous " << e.viscous << " local " << e.local_damping << " gravity "
                  << e.gravity_work << " boundary " << e.boundary_work << " balance "
                  << e.balance());
  CHECK(e.friction > 0.0);
  CHECK(e.viscous > 0.0);
  CHECK(e.local_damping > 0.0);
  CHECK(e.boundary_work > 0.0);
  CHECK(e.gravity_work > 0.0);
  CHECK(std::fabs(e.balance()) < 1e-3 * e.scale());
}

// A disc pressed between a fixed floor and a lid whose velocity changes at every step (50 Hz
// sinusoidal motion, always in contact, no dissipation): the ledger's error is the integrator's,
// second order in dt. Booking each step's wall work as dt F^n . v^(n-1) (the force of the pass
// before the move, the velocity of the move before) was first order: the error grew as
// sum dF dx / 2 and only halved with dt. Measured: max |balance| / max |boundary work| over
// 0.1 s = 4.3e-7 at dt = 1e-5 s and 1.1e-7 at 5e-6 s (ratio 4.0); the old booking gave 7.4e-3
// and 3.7e-3 (ratio 2.0).
namespace {
double driven_lid_residual(double dt, bool disc_lid = false) {
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.0);
  add_wall(w, {-0.05, 0.0}, {0.05, 0.0}, 1e6, 1e6, 0.0);
  const double r = 0.01;
  // The lid: a wall, or a fixed disc of the same size whose velocity is prescribed (0.2 mm preload).
  if (disc_lid) add_disc(w, 0.0, 3 * r - 3e-4, r, mat, 0.0, 0.0, true);
  else add_wall(w, {0.05, 2 * r - 2e-4}, {-0.05, 2 * r - 2e-4}, 1e6, 1e6, 0.0);
  add_disc(w, 0.0, r - 1e-4, r, mat);
  w.settings.dt = dt;
  w.initialize();
  const double omega = 2 * M_PI * 50.0, amp = 5e-5;  // lid travel +- 50 um about its start
  double worst = 0.0, work = 0.0;
  const auto steps = static_cast<std::int64_t>(std::llround(0.1 / dt));
  for (std::int64_t s = 0; s < steps; ++s) {
    const double t = (static_cast<double>(s) + 0.5) * dt;  // the move's midpoint
    const dem::Vec2 v{0.0, -amp * omega * std::cos(omega * t)};
    if (disc_lid) w.discs.vy[at(w, 0)] = v.y;
    else w.set_wall_nodes(1, w.walls[1].p1, w.walls[1].p2, v, v);
    w.step();
    const dem::EnergyLedger e = w.energy();
    worst = std::max(worst, std::fabs(e.balance()));
    work = std::max(work, std::fabs(e.boundary_work));
  }
  return worst / work;
}

// Second order: halving dt divides the residual by 4 (a first-order booking: by 2).
void check_second_order(double e1, double e2, double bound) {
  INFO("residual " << e1 << " at dt, " << e2 << " at dt/2");
  CHECK(e1 < bound);
  CHECK(e1 / e2 > 3.2);
  CHECK(e1 / e2 < 4.8);
}
}  // namespace

TEST_CASE("a driven wall's work is booked to second order in dt", "[dem][energy]") {
  check_second_order(driven_lid_residual(1e-5), driven_lid_residual(5e-6), 1e-4);
}

TEST_CASE("a prescribed disc's reaction work is booked to second order in dt", "[dem][energy]") {
  // The same with the lid a fixed disc driven at the same velocity: its reaction's work is booked
  // by the same trapezoid (integrate_range, finish_forces). Measured 1.8e-5 and 4.5e-6 (ratio 4.0);
  // the left rectangle it replaced, dt F^n . v, gave 3.4e-3 and 1.7e-3 (ratio 2.0).
  check_second_order(driven_lid_residual(1e-5, true), driven_lid_residual(5e-6, true), 1e-4);
}

TEST_CASE("mass scaling's re-derived masses: booked once, at a rebuild as mass_change, at a reconfigure as work",
          "[dem][energy]") {
  // A disc (r 10 mm, true mass 0.85 kg/m) coasts at 5 cm/s, with no contact, to the centre of an arc
  // of three fixed discs: each gets listed (within the skin) but never touched. With mass scaling
  // (dt = 1 ms, safety 0.8) its inertial mass is kt (dt/0.8)^2: 1.56 kg with the one-contact floor,
  // 4.69 kg once the three pairs are listed. Nothing works on it, so its kinetic energy changes
  // only with its mass: 1/2 (m' - m) v^2 = mass_change exactly (no force, so no dt^2 F^2 term), and
  // the balance stays at round-off. A reconfigure that doubles kn doubles the mass again: that
  // change is work by whoever reconfigured (boundary_work), not a second mass_change.
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.0);
  const double px = 0.02, d = 0.0135;
  for (double a : {-0.7, 0.0, 0.7}) add_disc(w, px + d * std::cos(a), d * std::sin(a), 0.003, mat, 0.0, 0.0, true);
  add_disc(w, 0.0, 0.0, 0.01, mat, 0.05, 0.0);
  w.settings.dt = 1e-3;
  w.settings.mass_scaling = true;
  w.settings.mass_scaling_dt = 1e-3;
  w.settings.min_coordination = 1;
  w.settings.skin = 0.002;  // pairs listed within 2 mm of touching, lists rebuilt every 1 mm of travel
  w.initialize();
  const std::size_t a = at(w, 3);
  const double m0 = 1.0 / w.discs.inv_mass[a];
  CHECK(m0 == Approx(1e6 * std::pow(1e-3 / 0.8, 2)));
  w.run(395);  // to x = 1.975 cm: all three listed from x = 1.85 cm on, none touched (gaps > 0.25 mm)
  const double m1 = 1.0 / w.discs.inv_mass[a];
  CHECK(m1 == Approx(3.0 * m0));
  CHECK(w.discs.vx[a] == 0.05);  // nothing touched it
  dem::EnergyLedger e = w.energy();
  CHECK(e.mass_change == Approx(0.5 * (m1 - m0) * 0.05 * 0.05));
  CHECK(std::fabs(e.balance()) < 1e-12);
  w.materials[0].kn = w.materials[0].ks = 2e6;
  w.reconfigure();
  const double m2 = 1.0 / w.discs.inv_mass[a];
  CHECK(m2 == Approx(2.0 * m1));
  e = w.energy();
  CHECK(e.mass_change == Approx(0.5 * (m1 - m0) * 0.05 * 0.05));  // unchanged
  CHECK(e.boundary_work == Approx(0.5 * (m2 - m1) * 0.05 * 0.05));
  CHECK(std::fabs(e.balance()) < 1e-12);
}

TEST_CASE("a stage change mid-run keeps the clock, the ledger and wall history by wall id", "[dem][energy][stages]") {
  // A disc on a rough floor pushed sideways at its centre by a constant force F below sliding:
  // it rolls, and its wall contact holds the static friction of rolling, F I/(I + m r^2) = F/3.
  // Then a stage change: the first wall of the list
  // (a far-away wall) is removed, so the floor's index shifts from 1 to 0, and friction is
  // raised. The clock and step go on, the floor contact keeps its shear force (history keyed by
  // wall id, not index) and the ledger stays closed across the change.
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  add_wall(w, {-1.0, 1.0}, {1.0, 1.0}, 1e6, 1e6, 0.5);    // id 1: a ceiling nobody touches
  add_wall(w, {-1.0, 0.0}, {1.0, 0.0}, 1e6, 1e6, 0.5);    // id 2: the floor
  w.walls[1].normal_damping_ratio = 0.5;
  w.walls[1].shear_damping_ratio = 0.5;
  const double r = 0.01, m = 2700 * M_PI * r * r, g = 9.81;
  add_disc(w, 0.0, r - m * g / 1e6, r, mat);
  w.discs.ext_fx[0] = 0.2 * m * g;  // below mu m g: sticks
  w.settings.gravity = {0.0, -g};
  w.settings.dt = 1e-5;
  w.settings.local_damping = 0.3;
  w.initialize();
  w.run(40000);
  const auto before = w.contacts();
  REQUIRE(before.size() == 1);
  const double fs = before[0].fs, t = w.time();
  const std::int64_t step = w.step_index();
  CHECK(std::fabs(fs) == Approx(0.2 * m * g / 3.0).epsilon(1e-2));  // local damping: ~0.1 %
  w.walls.erase(w.walls.begin());
  w.materials[0].friction = 0.9;
  w.reconfigure();
  CHECK(w.time() == t);
  CHECK(w.step_index() == step);
  const auto after = w.contacts();
  REQUIRE(after.size() == 1);
  CHECK(after[0].j == 2);
  CHECK(after[0].fs == fs);  // carried, not reset or taken from another wall
  w.run(1000);
  CHECK(w.time() == Approx(t + 1000 * 1e-5).epsilon(1e-12));
  const dem::EnergyLedger e = w.energy();
  CHECK(std::fabs(e.balance()) < 1e-3 * e.scale());
}
