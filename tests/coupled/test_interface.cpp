// DEM-FE interface checks (numerics.md section 6 (a), (d)): a layer of discs settled under
// gravity on an elastic FE block through walls slaved to the block's top nodes. The forces
// handed to the nodes equal the forces the discs exert on the walls (to round-off); at rest the
// vertical interface force equals the discs' weight, and the block's base reaction equals the
// discs' weight plus the soil's.
#include <catch2/catch.hpp>

#include <cmath>

#include "../dem/helpers.hpp"
#include "coupled/interface.hpp"
#include "fem/model.hpp"

using namespace ts;

TEST_CASE("discs settled on an FE block: interface force = their weight, base reaction = all weight", "[coupled]") {
  fem::Material soil;
  soil.model = fem::Material::Model::Elastic;  // E = 45 MPa, nu = 0.32, rho = 1850
  fem::Model fe(fem::rectangle(0.3, 0.15, 12, 6), soil);
  fe.set_edges(fem::EdgeBc::Roller, fem::EdgeBc::Roller, fem::EdgeBc::Fixed);
  fe.set_gravity(0.0, -9.81);
  fe.solve_static(0.8, 1e-8, 200000, fe.stable_dt());  // geostatic first (dashpots: none)

  dem::World w;
  w.settings.gravity = {0.0, -9.81};
  w.settings.local_damping = 0.7;
  const std::int32_t mat = test::add_material(w, 2700.0, 2e6, 2e6, 0.5);
  double weight = 0.0;
  for (int row = 0; row < 3; ++row)
    for (int k = 0; k < 14; ++k) {
      const double x = 0.0165 + 0.0205 * k + (row % 2 ? 0.005 : 0.0), y = 0.15 + 0.0105 + 0.021 * row;
      test::add_disc(w, x, y, 0.01, mat);
      weight += 2700.0 * M_PI * 1e-4 * 9.81;
    }
  // Frictionless side walls: all the weight goes down to the FE block.
  test::add_wall(w, {0.0, 0.14}, {0.0, 0.4}, 2e6, 2e6, 0.0);
  test::add_wall(w, {0.3, 0.14}, {0.3, 0.4}, 2e6, 2e6, 0.0);
  coupled::Interface iface(w, fe, 2e6, 2e6, 0.5);
  const double m_disc = 2700.0 * M_PI * 1e-4;
  const double dt = std::min(fe.stable_dt(), 0.1 * std::sqrt(m_disc / 2e6));
  w.settings.dt = dt;
  w.initialize();
  double max_mismatch = 0.0;
  for (int k = 0; k < 8000; ++k) {
    iface.step(dt, 0.8);
    // (a) forces to the nodes = forces on the walls, every step (the shape-function split).
    max_mismatch = std::max(max_mismatch, std::fabs(iface.node_force_y() - iface.wall_force_y()));
  }
  INFO("interface force " << iface.node_force_y() << " N/m, disc weight " << weight << " N/m");
  CHECK(max_mismatch <= 1e-9 * weight);
  // (d) At rest (local damping on both sides), the interface carries the discs' weight (1e-4:
  // what is left of the settling motion after 8,000 steps; measured 3e-6).
  CHECK(-iface.node_force_y() == Approx(weight).epsilon(1e-4));
  // Base reaction of the fixed nodes = -(soil force + gravity) there = soil + disc weight.
  double reaction = 0.0, soil_weight = 0.0;
  for (int nd : fe.mesh().bottom) reaction -= fe.soil_fy()[static_cast<std::size_t>(nd)] + fe.mass()[static_cast<std::size_t>(nd)] * -9.81;
  for (double mnode : fe.mass()) soil_weight += mnode * 9.81;
  INFO("base reaction " << reaction << " N/m, soil + discs " << soil_weight + weight);
  CHECK(reaction == Approx(soil_weight + weight).epsilon(1e-4));
  CHECK(soil_weight == Approx(1850.0 * 9.81 * 0.3 * 0.15).epsilon(1e-12));
}

namespace {
// Twelve discs, one on the middle of each FE top edge segment, each pushed down by p x 25 mm:
// the wall-force split hands every interior node F and the end nodes F/2, the consistent load of a
// uniform pressure p on the weightless, laterally confined layer: 1D compression, settlement
// p H / M with M = K + 4G/3 = 64.4 MPa. `dt_over_fe` sets the common step as a multiple of the FE
// stable step (above 1 only with FE subcycling); the discs are heavy enough for the DEM to be stable.
struct LayerResult {
  double settlement, expected, force, p, work_walls, work_nodes;
};
LayerResult press_layer(double dt_over_fe, int subcycles, double density) {
  fem::Material soil;
  soil.model = fem::Material::Model::Elastic;
  fem::Model fe(fem::rectangle(0.3, 0.15, 12, 6), soil);
  fe.set_edges(fem::EdgeBc::Roller, fem::EdgeBc::Roller, fem::EdgeBc::Fixed);
  fe.activate_dashpots();
  dem::World w;
  w.settings.local_damping = 0.7;
  const std::int32_t mat = test::add_material(w, density, 2e7, 2e7, 0.5);
  const double p = 50e3, r = 0.0125;
  for (int k = 0; k < 12; ++k) {
    const std::size_t i = test::add_disc(w, r + 2 * r * k, 0.15 + r, r, mat);
    w.discs.ext_fy[i] = -p * 2 * r;
  }
  test::add_wall(w, {0.0, 0.14}, {0.0, 0.3}, 2e7, 2e7, 0.0);
  test::add_wall(w, {0.3, 0.14}, {0.3, 0.3}, 2e7, 2e7, 0.0);
  coupled::Interface iface(w, fe, 2e7, 2e7, 0.5);
  iface.set_subcycles(subcycles);
  // dt_over_fe <= 0: the original set-up's step, min(FE stable step, 0.1 sqrt(m / k)).
  const double dt = dt_over_fe > 0.0 ? dt_over_fe * fe.stable_dt()
                                     : std::min(fe.stable_dt(), 0.1 * std::sqrt(density * M_PI * r * r / 2e7));
  REQUIRE(dt < 0.2 * std::sqrt(density * M_PI * r * r / 2e7));  // DEM side stable
  w.settings.dt = dt;
  w.initialize();
  for (int k = 0; k < 20000; ++k) iface.step(dt, 0.8);
  double s = 0.0;
  for (int nd : fe.mesh().top) s -= fe.uy()[static_cast<std::size_t>(nd)];
  s /= static_cast<double>(fe.mesh().top.size());
  return {s, p * 0.15 / soil.constrained(), -iface.node_force_y(), p, iface.work_walls(), iface.work_nodes()};
}
}  // namespace

TEST_CASE("a DEM layer pressing an FE layer: settlement p H / M (numerics.md section 7, item 13 ii)", "[coupled]") {
  const LayerResult r = press_layer(0.0, 1, 2700.0);
  INFO("settlement " << r.settlement << " m, p H / M = " << r.expected << ", interface force " << r.force);
  CHECK(r.force == Approx(r.p * 0.3).epsilon(1e-4));
  CHECK(r.settlement == Approx(r.expected).epsilon(1e-5));  // at rest after 20,000 damped steps
  // Power audit (numerics.md 6 (b)): the work of the forces handed over, along the walls' motion,
  // equals the work the nodes receive, to round-off; it is the work p x 0.3 m x settlement / 2 of a
  // linear spring loaded quasi-statically, plus the damped dynamic part: positive and of that order.
  INFO("work walls " << r.work_walls << " J/m, nodes " << r.work_nodes << " J/m");
  CHECK(std::fabs(r.work_walls - r.work_nodes) <= 1e-9 * std::fabs(r.work_nodes));
  CHECK(r.work_nodes > 0.5 * 0.5 * r.p * 0.3 * r.expected);
}

TEST_CASE("FE subcycling: a DEM step 2.5 x the FE stable step with 3 FE substeps gives p H / M and a closed power audit", "[coupled]") {
  const LayerResult r = press_layer(2.5, 3, 2700.0 * 200);
  INFO("settlement " << r.settlement << " m, p H / M = " << r.expected << ", interface force " << r.force);
  CHECK(r.force == Approx(r.p * 0.3).epsilon(1e-4));
  CHECK(r.settlement == Approx(r.expected).epsilon(1e-5));
  INFO("work walls " << r.work_walls << " J/m, nodes " << r.work_nodes << " J/m");
  CHECK(std::fabs(r.work_walls - r.work_nodes) <= 1e-9 * std::fabs(r.work_nodes));
  CHECK(r.work_nodes > 0.5 * 0.5 * r.p * 0.3 * r.expected);
}
