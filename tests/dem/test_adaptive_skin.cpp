// SolverSettings::adaptive_skin: a disc that moved far over the last interval gets its own extra
// reach (Discs::skin_extra), so a few fast discs no longer set the rebuild rate. Tested as an
// adversary would use it: a settled packing in a box whose fragments are kicked at random to
// several times the bulk's speed, with checkpoints and restarts at random steps, against
//  - an O(N^2) search of the overlapping pairs and disc-wall contacts at every step (no contact
//    may be missed: the rule that makes the list safe is the per-disc allowance);
//  - the same world with a uniform skin: without mass scaling and reordering the listed pairs
//    beyond a contact add zero forces, so the trajectories must be the same bit for bit, with
//    fewer rebuilds;
//  - with mass scaling, the inertial masses the skin alone gives (the extra pairs do not count).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

constexpr double kBox = 0.2, kCellY = 0.155;

// How a world of the test is made: a box (floor and side walls, gravity), a periodic cell in x
// over a floor, or a periodic cell in x and y without walls or gravity (a dense gas).
enum class Scene { box, periodic_floor, periodic_gas };

struct Options {
  double adaptive = 16.0;
  Scene scene = Scene::box;
  int threads = 1;
  int reorder_every = 0;  // 0: the same summation order with and without extras
  bool fix_bottom = false;  // the bottom row fixed, sinking through the floor faster than the bulk moves (fixed discs get no extra)
  double dt = 0.0;          // 0: automatic
};

dem::World packing(const Options& o) {
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5, 0.3, 0.3);  // the bulk settles; a kicked fragment flies on
  if (o.scene != Scene::periodic_gas) add_wall(w, {0.0, 0.0}, {kBox, 0.0}, 1e6, 1e6, 0.5);
  if (o.scene == Scene::box) {
    add_wall(w, {0.0, 0.3}, {0.0, 0.0}, 1e6, 1e6, 0.5);
    add_wall(w, {kBox, 0.0}, {kBox, 0.3}, 1e6, 1e6, 0.5);
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double v = o.scene == Scene::periodic_gas ? 0.1 : 0.02;
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 16; ++b) {
      const bool fixed = o.fix_bottom && a == 0;
      const double vy = o.scene == Scene::periodic_gas ? v * (u(rng) - 0.5) : fixed ? -0.1 : 0.0;
      add_disc(w, 0.007 + 0.0117 * b, 0.008 + 0.0125 * a, 0.002 + 0.0035 * u(rng), mat, fixed ? 0.0 : v * (u(rng) - 0.5), vy,
               fixed);
    }
  if (o.scene != Scene::box) {
    w.cell.px = true;
    w.cell.xhi = kBox;
  }
  if (o.scene == Scene::periodic_gas) {
    w.cell.py = true;
    w.cell.yhi = kCellY;
  } else {
    w.settings.gravity = {0.0, -9.81};
  }
  w.settings.local_damping = 0.0;
  w.settings.threads = o.threads;
  w.settings.reorder_every = o.reorder_every;
  w.settings.adaptive_skin = o.adaptive;
  w.settings.dt = o.dt;
  w.initialize();
  return w;
}

// Kicks a few free discs (chosen by the seed, the same in every world) to 0.5-2 m/s: fragments
// flung through the packing, 20-80 times the bulk's speed.
void kick(dem::World& w, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    const int t = static_cast<int>(u(rng) * static_cast<double>(w.discs.size())) % static_cast<int>(w.discs.size());
    const std::size_t i = w.index_of_tag(t);
    const double speed = 0.5 + 1.5 * u(rng), angle = 2.0 * M_PI * u(rng);
    if (w.discs.fixed[i] != 0) continue;
    w.discs.vx[i] = speed * std::cos(angle);
    w.discs.vy[i] = speed * std::sin(angle);
  }
}

using Pairs = std::set<std::pair<std::int64_t, std::int64_t>>;

// Every overlapping disc pair and disc-wall contact by an O(N^2) search (ids; walls as -id).
Pairs brute_force(const dem::World& w) {
  Pairs out;
  const dem::Discs& d = w.discs;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t j = i + 1; j < d.size(); ++j) {
      if (d.fixed[i] == 1 && d.fixed[j] == 1) continue;  // two fixed discs do not interact
      double dx = d.x[j] - d.x[i], dy = d.y[j] - d.y[i];
      if (w.cell.px) dx -= w.cell.lx() * std::round(dx / w.cell.lx());
      if (w.cell.py) dy -= w.cell.ly() * std::round(dy / w.cell.ly());
      const double r = d.radius[i] + d.radius[j];
      if (dx * dx + dy * dy < r * r) out.insert({std::min(d.id[i], d.id[j]), std::max(d.id[i], d.id[j])});
    }
    for (const dem::Wall& W : w.walls) {
      if (d.fixed[i] == 1) break;  // a fixed disc makes no wall contact
      const double ex = W.p2.x - W.p1.x, ey = W.p2.y - W.p1.y;
      double xi = d.x[i];
      if (w.cell.px) xi -= w.cell.lx() * std::floor((xi - w.cell.xlo) / w.cell.lx());
      const double t = std::clamp(((xi - W.p1.x) * ex + (d.y[i] - W.p1.y) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
      const double qx = W.p1.x + t * ex - xi, qy = W.p1.y + t * ey - d.y[i];
      if (qx * qx + qy * qy < d.radius[i] * d.radius[i]) out.insert({d.id[i], -W.id});
    }
  }
  return out;
}

Pairs listed_contacts(const dem::World& w) {
  Pairs out;
  for (const dem::ContactView& c : w.contacts()) {
    if (c.wall) out.insert({c.i == 0 ? c.j : c.i, -c.j});
    else out.insert({std::min(c.i, c.j), std::max(c.i, c.j)});
  }
  return out;
}

}  // namespace

TEST_CASE("adaptive skin: no contact is missed among fragments flung through a packing, across restarts", "[dem][neighbor][adaptive]") {
  struct Case {
    const char* name;
    Options o;
  };
  const Case cases[] = {
      {"box, bottom row fixed", {16.0, Scene::box, 1, 0, true}},
      {"box, 2 threads, reordered every 3 rebuilds", {16.0, Scene::box, 2, 3, false}},
      {"periodic gas (x and y, no walls), reordered every 5", {16.0, Scene::periodic_gas, 1, 5, false}},
      {"periodic in x over a floor", {16.0, Scene::periodic_floor, 1, 0, false}},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    dem::World w = packing(c.o);
    std::mt19937 rng(11), restart(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // Steps at which a disc with an extra was more than half the skin from where the list was
    // built: the extra was what kept its contacts listed.
    int grown_steps = 0, mattered = 0, restarts = 0;
    bool fixed_grown = false;
    for (int s = 0; s < 4000; ++s) {
      if (s % 150 == 0) kick(w, rng);
      w.step();
      bool grown = false, beyond_half = false;
      for (std::size_t i = 0; i < w.discs.size(); ++i)
        if (w.discs.skin_extra[i] > 0.0) {
          grown = true;
          fixed_grown = fixed_grown || w.discs.fixed[i] != 0;
          double dx = w.discs.x[i] - w.discs.x_build[i], dy = w.discs.y[i] - w.discs.y_build[i];
          if (w.cell.px) dx -= w.cell.lx() * std::round(dx / w.cell.lx());
          if (w.cell.py) dy -= w.cell.ly() * std::round(dy / w.cell.ly());
          beyond_half = beyond_half || std::hypot(dx, dy) > 0.5 * w.skin();
        }
      grown_steps += grown ? 1 : 0;
      mattered += beyond_half ? 1 : 0;
      if (s % 4 == 0 || grown) {
        const Pairs truth = brute_force(w), listed = listed_contacts(w);
        INFO("step " << s);
        REQUIRE(listed == truth);
      }
      if (u(restart) > 0.995) {  // about 20 restarts: checkpoint, a fresh world of the scene, load
        std::stringstream ck;
        w.save(ck);
        w = packing(c.o);
        w.load(ck);
        ++restarts;
      }
    }
    CHECK(restarts > 5);
    CHECK_FALSE(fixed_grown);
    if (c.o.scene == Scene::periodic_floor) {
      // A periodic cell with walls gets no extras (offline/dem/README.md: a disc-wall pair is
      // measured at the unwrapped position).
      CHECK(grown_steps == 0);
    } else {
      // The extra reach was in use (every such step is compared with the truth), and it was
      // needed: discs went further than the uniform skin's allowance between rebuilds
      // (otherwise this tested only the uniform skin).
      CHECK(grown_steps > 500);
      CHECK(mattered > 100);
    }
  }
}

TEST_CASE("adaptive skin: a disc that crossed a periodic face did not move a cell length", "[dem][neighbor][adaptive]") {
  // A lattice of discs apart from each other, all drifting at the same velocity through a cell
  // periodic in x and y: every disc moves as far as the bulk, so none may get an extra, also
  // the ones whose wrapped position jumped by a cell length at a rebuild.
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b) add_disc(w, 0.01 + 0.02 * b, 0.01 + 0.02 * a, 0.004, mat, 0.7, 0.3);
  w.cell.px = w.cell.py = true;
  w.cell.xhi = w.cell.yhi = 0.2;
  w.settings.threads = 1;
  w.settings.adaptive_skin = 16.0;
  w.initialize();
  int crossed = 0;
  double x0 = w.discs.x[0];
  for (int s = 0; s < 3000; ++s) {
    w.step();
    for (double e : w.discs.skin_extra) REQUIRE(e == 0.0);
    crossed += std::abs(w.discs.x[w.index_of_tag(0)] - x0) > 0.1 ? 1 : 0;
    x0 = w.discs.x[w.index_of_tag(0)];
  }
  INFO("rebuilds " << w.rebuilds());
  CHECK(w.rebuilds() > 20);
  CHECK(crossed >= 1);  // the drift carried the discs across a face
}

TEST_CASE("adaptive skin: the same trajectory as the uniform skin, bit for bit, with fewer rebuilds", "[dem][neighbor][adaptive]") {
  // A fixed step (the automatic one of the start): the rebuilds, which differ, do not re-derive it.
  Options uniform;
  uniform.adaptive = 0.0;
  uniform.dt = packing(uniform).dt();
  REQUIRE(uniform.dt > 0.0);
  Options adaptive = uniform;
  adaptive.adaptive = 16.0;
  dem::World a = packing(uniform), b = packing(adaptive);
  std::mt19937 ra(11), rb(11);
  for (int s = 0; s < 6000; ++s) {
    if (s % 150 == 0) {
      kick(a, ra);
      kick(b, rb);
    }
    a.step();
    b.step();
  }
  REQUIRE(a.active_contacts() > 100);  // a packing, not a gas
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.discs.size(); ++i)
    differ += (a.discs.x[i] != b.discs.x[i] || a.discs.y[i] != b.discs.y[i] || a.discs.vx[i] != b.discs.vx[i] ||
               a.discs.vy[i] != b.discs.vy[i] || a.discs.omega[i] != b.discs.omega[i])
                  ? 1
                  : 0;
  CHECK(differ == 0);
  CHECK(a.energy().friction == b.energy().friction);
  // The fragments no longer set the rate for everyone.
  INFO("rebuilds: uniform " << a.rebuilds() << ", adaptive " << b.rebuilds());
  CHECK(3 * b.rebuilds() < 2 * a.rebuilds());
}

TEST_CASE("adaptive skin: mass scaling counts only the pairs within the skin", "[dem][neighbor][adaptive]") {
  // A hexagonal lattice of equal discs 0.2 mm apart (within the skin) at rest, every disc
  // scaled, three of them kicked. Until their first rebuild the uniform and the adaptive world
  // are the same (no disc has an extra yet), so they make it at the same step from the same
  // positions; there the kicked discs get extras that list their second ring of neighbours too,
  // 1 mm discs 0.2 mm apart, a skin of 0.5 mm,
  // and the masses derived must still be the uniform skin's, exactly.
  auto lattice = [](double adaptive) {
    dem::World w;
    auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
    const double r = 0.001, a = 2.0 * r + 0.0002;
    for (int row = 0; row < 12; ++row)
      for (int col = 0; col < 12; ++col) add_disc(w, 0.01 + a * (col + 0.5 * (row % 2)), 0.01 + a * std::sqrt(0.75) * row, r, mat);
    w.settings.threads = 1;
    w.settings.skin = 0.0005;
    w.settings.adaptive_skin = adaptive;
    w.settings.min_coordination = 1;  // the listed pairs, not the floor, decide the masses
    w.settings.mass_scaling = true;
    w.settings.mass_scaling_dt = 3.0 * 0.8 * std::sqrt(2700 * M_PI * r * r / (6.0 * 1e6));
    w.initialize();
    for (int t : {40, 77, 100}) w.discs.vx[w.index_of_tag(t)] = 1.0;
    return w;
  };
  dem::World a = lattice(0.0), b = lattice(16.0);
  const std::int64_t r0 = a.rebuilds();
  for (int s = 0; s < 200 && a.rebuilds() == r0; ++s) {
    a.step();
    b.step();
  }
  REQUIRE(a.rebuilds() == r0 + 1);
  REQUIRE(b.rebuilds() == r0 + 1);
  std::size_t grown = 0, scaled = 0;
  for (std::size_t i = 0; i < a.discs.size(); ++i) {
    // Reaching the second ring of neighbours: a gap of sqrt(3) 2.2 - 2 = 1.81 mm, less the skin.
    grown += b.discs.skin_extra[i] > 0.00131 ? 1 : 0;
    REQUIRE(a.discs.inv_mass[i] == b.discs.inv_mass[i]);
    REQUIRE(a.discs.inv_inertia[i] == b.discs.inv_inertia[i]);
    scaled += a.discs.inv_mass[i] < 1.0 / a.discs.mass[i] ? 1 : 0;
  }
  CHECK(grown >= 3);
  CHECK(scaled == a.discs.size());
}
