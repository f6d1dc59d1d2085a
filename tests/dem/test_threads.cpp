// Results with 1 and 2 threads agree. Each contact's force is computed once and summed per
// disc in a fixed order (i side in row order, j side by slots), so the trajectories are in
// fact bitwise identical; the test allows round-off only.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

dem::World settling_packing(int threads) {
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5, 0.05, 0.05);
  add_wall(w, {0.0, 0.0}, {0.4, 0.0}, 1e6, 1e6, 0.5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int a = 0; a < 20; ++a) {
    for (int b = 0; b < 25; ++b) {
      add_disc(w, 0.008 + 0.016 * b, 0.01 + 0.017 * a, 0.004 + 0.0035 * u(rng), mat,
               0.1 * (u(rng) - 0.5), 0.0);
    }
  }
  w.cell.px = true;
  w.cell.xhi = 0.4;
  w.settings.gravity = {0.0, -9.81};
  w.settings.local_damping = 0.1;
  w.settings.threads = threads;
  w.initialize();
  return w;
}

}  // namespace

TEST_CASE("1 and 2 threads give the same trajectories", "[dem][threads]") {
  dem::World a = settling_packing(1);
  dem::World b = settling_packing(2);
  a.run(3000);
  b.run(3000);
  REQUIRE(a.active_contacts() > 200);
  REQUIRE(a.rebuilds() > 1);
  double worst = 0.0;
  for (int t = 0; t < static_cast<int>(a.discs.size()); ++t) {
    const std::size_t i = at(a, t), j = at(b, t);
    worst = std::max({worst, std::fabs(a.discs.x[i] - b.discs.x[j]),
                      std::fabs(a.discs.y[i] - b.discs.y[j])});
  }
  // Round-off on positions of order 0.1 m.
  CHECK(worst <= 1e-15);
  CHECK(a.active_contacts() == b.active_contacts());
}

TEST_CASE("the step profile times every step and changes nothing", "[dem][threads]") {
  // SolverSettings::profile only reads a clock: the trajectory is bit for bit the same with it
  // on, every step is counted, and each phase gets a non-negative share of the time.
  for (int threads : {1, 2}) {
    dem::World a = settling_packing(threads), b = settling_packing(threads);
    b.settings.profile = true;
    a.run(3000);
    b.run(3000);
    for (std::size_t i = 0; i < a.discs.size(); ++i) {
      REQUIRE(a.discs.x[i] == b.discs.x[i]);
      REQUIRE(a.discs.y[i] == b.discs.y[i]);
    }
    const dem::StepProfile& p = b.profile;
    CHECK(p.steps == 3000);
    CHECK(a.profile.steps == 0);
    for (double t : {p.fixes, p.integrate, p.rebuild, p.pairs, p.walls, p.bonds, p.reduce, p.finish}) CHECK(t >= 0.0);
    CHECK(p.pairs > 0.0);
    CHECK(p.rebuild > 0.0);  // a settling packing rebuilds its lists
    CHECK(b.rebuilds() > 0);
  }
}

TEST_CASE("fixed mass scaling derives the inertial masses once; the default follows the rebuilds", "[dem][threads]") {
  // SolverSettings::mass_scaling_fixed: the scaled masses of initialize() are kept through the
  // neighbour rebuilds of a settling packing (and the run stays stable at the scaled step); without
  // it they are re-derived from the pairs listed at each rebuild, so they change as the packing
  // closes up.
  auto run = [](bool fixed) {
    dem::World w = settling_packing(1);
    w.settings.mass_scaling = true;
    w.settings.mass_scaling_dt = 4.0 * w.dt();  // well above the stable step: every disc is scaled
    w.settings.mass_scaling_fixed = fixed;
    w.reconfigure();
    const std::vector<double> m0 = w.discs.inv_mass;
    const std::int64_t r0 = w.rebuilds();
    w.run(4000);
    REQUIRE(w.rebuilds() > r0 + 5);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < m0.size(); ++i) changed += w.discs.inv_mass[i] != m0[i];
    return changed;
  };
  CHECK(run(true) == 0);
  CHECK(run(false) > 0);
}
