// Wall surfaces (Wall::surface): a disc makes one contact with a polyline of segments, with the
// closest one, so its overlap is continuous and no energy appears where a vertex turns concave.
// Checked by energy conservation of a disc pressed into, and sliding across, a shallow V (the
// shape an FE surface takes under a grain), against the per-wall rule that this replaces for
// surfaces; and by the shear spring's force carried from one segment to the next.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

constexpr double kPush = 1e4;  // N/m, pressing the disc down: 1 mm of overlap at kn = 1e7 N/m

// A shallow V (each side 1.1 deg down to a vertex 1 mm below its ends at x = +-0.05 m), a disc
// pressed into it by a constant load and sliding across it at `vx`, frictionless or not.
dem::World disc_across_a_v(std::int32_t surface, double friction, double vx) {
  dem::World w;
  const auto mat = add_material(w, 2700, 1e7, 1e7, friction);
  add_disc(w, -0.03, 0.01 - 0.001 - 0.0004, 0.01, mat, vx, 0.0);
  add_wall(w, {-0.05, 0.0}, {0.0, -0.001}, 1e7, 1e7, friction);
  add_wall(w, {0.0, -0.001}, {0.05, 0.0}, 1e7, 1e7, friction);
  for (dem::Wall& x : w.walls) x.surface = surface;
  dem::BodyLoad down;
  down.disc_tag = 0;
  down.fy = -kPush;
  w.loads.push_back(down);
  w.settings.dt = 1e-6;
  w.initialize();
  return w;
}

// The largest jump of the ledger's balance over one step, over the energy of the pressed
// contact kPush^2 / (2 kn) = 5 J; and how often the disc crossed the vertex (x = 0).
double worst_step_jump(dem::World& w, int steps, int& crossings) {
  double last = w.energy().balance(), worst = 0.0;
  crossings = 0;
  for (int s = 0; s < steps; ++s) {
    const double x0 = w.discs.x[0];
    w.step();
    crossings += (x0 < 0.0) != (w.discs.x[0] < 0.0);
    const double b = w.energy().balance();
    worst = std::max(worst, std::fabs(b - last));
    last = b;
  }
  return worst / (kPush * kPush / 2e7);
}

}  // namespace

TEST_CASE("a disc pressed across a shallow V: one contact with the surface conserves energy; per-wall contacts create it",
          "[dem][walls][energy]") {
  // Frictionless, no damping: the disc swings to and fro across the vertex (the V's slopes pull
  // it back). Away from the vertex the balance carries leapfrog's O((omega dt)^2) oscillation
  // (omega = sqrt(kn / m) = 3.4e3 rad/s, dt = 1e-6 s: ~1e-5 of the contact's energy). At the
  // vertex the closest segment changes and the force turns by the V's 2.3 deg within a step: at
  // most F 2 theta v dt = 1e4 x 0.04 x 3.9 x 1e-6 = 1.6e-3 J (v at the vertex from the load's work
  // over the 0.6 mm drop), 3.1e-4 of the contact's energy; measured 9.4e-5.
  int crossed_smooth = 0, crossed_segments = 0;
  dem::World smooth = disc_across_a_v(1, 0.0, 1.0);
  const double jump_smooth = worst_step_jump(smooth, 60000, crossed_smooth);
  dem::World segments = disc_across_a_v(0, 0.0, 1.0);
  const double jump_segments = worst_step_jump(segments, 60000, crossed_segments);
  INFO("largest one-step change of the balance over the contact's energy: surface " << jump_smooth << ", per-wall " << jump_segments
       << "; vertex crossings " << crossed_smooth << ", " << crossed_segments);
  REQUIRE(crossed_smooth >= 2);
  REQUIRE(crossed_segments >= 1);
  CHECK(jump_smooth < 3.2e-4);
  // The per-wall rule: near the vertex the second face's contact starts with about the first's
  // overlap, 1 mm against the V's depth: the force doubles in a step and energy of order the
  // contact's own appears (measured 0.99 of it here).
  CHECK(jump_segments > 1e-2);
  const dem::EnergyLedger e = smooth.energy();
  CHECK(std::fabs(e.balance()) < 1e-3 * e.scale());
}

TEST_CASE("a surface's contact history moves to the closest segment: the friction force is not lost at a vertex",
          "[dem][walls][friction]") {
  // Driven across at 0.5 m/s without turning, with friction 0.3: the shear spring is at the
  // Coulomb cap, mu fn. Moving the history along with the contact keeps it there over the vertex;
  // a fresh spring would need mu fn / (ks vs dt) = 3e3 / 5 = 600 steps to build up again.
  dem::World w = disc_across_a_v(1, 0.3, 0.5);
  dem::VelocityDrive slide;
  slide.disc_tag = 0;
  slide.dofs = dem::VelocityDrive::X | dem::VelocityDrive::Rotation;
  slide.vx = 0.5;
  w.drives.push_back(slide);
  w.reconfigure();
  double worst = 1e300;
  int crossings = 0;
  std::int64_t last_wall = -1;
  for (int s = 0; s < 100000; ++s) {  // x from -0.03 to +0.02 m
    w.step();
    for (const dem::ContactView& c : w.contacts()) {
      if (!c.wall) continue;
      if (last_wall >= 0 && c.j != last_wall) ++crossings;
      last_wall = c.j;
      if (s > 2000 && c.fn > 0.0) worst = std::min(worst, std::fabs(c.fs) / (0.3 * c.fn));
    }
  }
  CHECK(w.discs.x[0] > 0.015);
  INFO("crossings " << crossings << ", smallest |fs| / (mu fn) while sliding " << worst);
  REQUIRE(crossings >= 1);
  CHECK(worst > 0.95);
  // The shear spring's stored energy, (mu fn)^2 / 2 ks = 0.45 J, moved with the contact: had it
  // been dropped at the vertex, the ledger would be short by that much.
  const dem::EnergyLedger e = w.energy();
  INFO("balance " << e.balance() << " of scale " << e.scale());
  CHECK(std::fabs(e.balance()) < 0.05);
}

namespace {
// A ridge: two segments of one surface rising 1 mm to a vertex at x = 0, and (optionally) a wall
// of no surface hanging down from the vertex, listed between the two segments: the first wall at
// the vertex owns it, and so does the surface's other segment.
dem::World disc_over_a_ridge(bool post, int threads) {
  dem::World w;
  const auto mat = add_material(w, 2700, 1e7, 1e7, 0.3);
  add_disc(w, -0.02, 0.01 + 0.0006 - 0.001, 0.01, mat);
  add_wall(w, {-0.05, 0.0}, {0.0, 0.001}, 1e7, 1e7, 0.3);
  if (post) add_wall(w, {0.0, 0.001}, {0.0, -0.05}, 1e7, 1e7, 0.3);
  add_wall(w, {0.0, 0.001}, {0.05, 0.0}, 1e7, 1e7, 0.3);
  w.walls.front().surface = w.walls.back().surface = 1;
  dem::BodyLoad down;
  down.disc_tag = 0;
  down.fy = -kPush;
  w.loads.push_back(down);
  dem::VelocityDrive slide;  // rolls across: x driven, the spin free
  slide.disc_tag = 0;
  slide.dofs = dem::VelocityDrive::X;
  slide.vx = 0.5;
  w.drives.push_back(slide);
  w.settings.dt = 1e-6;
  w.settings.threads = threads;
  w.initialize();
  return w;
}
}  // namespace

TEST_CASE("over a convex vertex of a surface a disc has one contact, never none; threads and restarts change nothing",
          "[dem][walls][checkpoint]") {
  for (bool post : {false, true}) {
    dem::World w = disc_over_a_ridge(post, 1);
    int worst_low = 1, worst_high = 1;
    for (int s = 0; s < 80000; ++s) {  // x from -0.02 to +0.02 m, over the vertex
      w.step();
      const int n = static_cast<int>(w.active_wall_contacts());
      worst_low = std::min(worst_low, n);
      worst_high = std::max(worst_high, n);
    }
    INFO((post ? "with" : "without") << " a wall of no surface at the vertex");
    CHECK(w.discs.x[0] > 0.015);
    CHECK(worst_low == 1);   // pressed by 10 kN/m, it is always in touch
    CHECK(worst_high == 1);  // and with one segment only
  }
  // Bit for bit on two threads (rows of wall entries are cut whole) and across a checkpoint.
  dem::World one = disc_over_a_ridge(true, 1), two = disc_over_a_ridge(true, 2);
  one.run(40000);
  two.run(40000);
  std::stringstream ck;
  two.save(ck);
  dem::World resumed = disc_over_a_ridge(true, 2);
  resumed.load(ck);
  one.run(40000);
  resumed.run(40000);
  CHECK(one.discs.x[0] == resumed.discs.x[0]);
  CHECK(one.discs.y[0] == resumed.discs.y[0]);
  CHECK(one.discs.omega[0] == resumed.discs.omega[0]);
  CHECK(one.energy().friction == resumed.energy().friction);
}

TEST_CASE("a surface whose segments differ in their contact coefficients is refused", "[dem][walls]") {
  dem::World w = disc_across_a_v(1, 0.0, 0.0);
  w.walls[1].kn = 2e7;
  CHECK_THROWS_WITH(w.reconfigure(), Catch::Contains("wall 2: a segment of surface 1 with contact coefficients other than wall 1's"));
}
