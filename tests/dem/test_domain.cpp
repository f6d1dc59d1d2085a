// The domain (dem::Domain): a free disc whose centre leaves it is retired at the next neighbour
// rebuild, where it is, with its energy booked as EnergyLedger::lost; nothing else is touched.
// Checked against ballistics (a disc thrown out of an open box), against the documented rules in
// a random gas with restarts from checkpoints between its steps, and on bad set-ups.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <sstream>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

constexpr double kG = 9.81;

// A disc resting on a base wall, and a disc thrown from inside the open box over its right wall
// (the box: base y = 0 from x = 0 to 0.3, side walls to y = 0.1).
dem::World thrown_out_of_a_box(double vx, double vy) {
  dem::World w;
  const auto mat = add_material(w, 2700, 1e7, 1e7, 0.5);
  add_disc(w, 0.05, 0.01, 0.01, mat);           // tag 0: resting on the base
  add_disc(w, 0.25, 0.05, 0.008, mat, vx, vy);  // tag 1: thrown
  add_wall(w, {0.0, 0.0}, {0.3, 0.0}, 1e7, 1e7, 0.5);
  add_wall(w, {0.0, 0.0}, {0.0, 0.1}, 1e7, 1e7, 0.5);
  add_wall(w, {0.3, 0.0}, {0.3, 0.1}, 1e7, 1e7, 0.5);
  w.settings.gravity = {0.0, -kG};
  w.settings.dt = 1e-5;
  w.settings.domain = {-0.1, 1.0, -0.05, 1.0};
  w.initialize();
  return w;
}

}  // namespace

TEST_CASE("a disc thrown out of an open box is retired where it leaves the domain, its energy booked", "[dem][domain][energy]") {
  const double vx = 1.0, vy = 1.5, y0 = 0.05;
  dem::World w = thrown_out_of_a_box(vx, vy);
  const double m = w.discs.mass[at(w, 1)];
  const double e_start = w.energy().kinetic;
  // Free flight from (0.25, 0.05): over the side wall's top (at x = 0.3, t = 0.05 s, y = 0.113 m,
  // clear of its end by more than the radius), apex 0.05 + vy^2 / 2g = 0.165 m at x = 0.40 m, then
  // down through the domain's floor y = -0.05 at t = (vy + sqrt(vy^2 + 2 g 0.1)) / g = 0.362 s,
  // x = 0.612 m, outside the box. 40,000 steps.
  std::int64_t rebuilds_at_loss = -1;
  for (int s = 0; s < 40000; ++s) {
    w.step();
    if (rebuilds_at_loss < 0 && !w.lost.empty()) rebuilds_at_loss = w.rebuilds();
  }
  REQUIRE(w.lost.size() == 1);
  const dem::LostDisc& l = w.lost[0];
  CHECK(l.id == w.discs.id[at(w, 1)]);
  CHECK(l.tag == 1);
  CHECK(l.bonds == 0);
  const std::size_t i = at(w, 1);
  CHECK(w.discs.fixed[i] == dem::kLostDisc);
  CHECK(w.discs.vx[i] == 0.0);
  CHECK(w.discs.vy[i] == 0.0);
  // Retired at the first rebuild after it left: outside the domain by less than half the skin
  // plus a step's travel (a rebuild comes once a disc has moved half the skin).
  const double travel = 0.5 * w.skin() + w.dt() * std::hypot(vx, std::hypot(vy, kG * 0.4));
  CHECK(l.y < -0.05);
  CHECK(l.y > -0.05 - travel);
  // Where and how fast, by ballistics: x = x0 + vx t exactly (no force across), and the energy
  // equation v^2 = v0^2 - 2 g (y - y0) (leapfrog is exact for a constant force).
  CHECK(l.vx == Approx(vx).epsilon(1e-12));
  CHECK(l.x == Approx(0.25 + vx * l.time).epsilon(1e-9));
  const double vy_exit = -std::sqrt(vy * vy - 2.0 * kG * (l.y - y0));
  CHECK(l.vy == Approx(vy_exit).epsilon(1e-6));
  // It took its kinetic energy, 1/2 m v^2, and that is what the ledger books as lost; the
  // ledger still closes (gravity did m g (y0 - y) of work on it).
  const double ke_exit = 0.5 * m * (l.vx * l.vx + l.vy * l.vy);
  CHECK(l.energy == Approx(ke_exit).epsilon(1e-9));
  CHECK(l.energy == Approx(0.5 * m * (vx * vx + vy * vy) + m * kG * (y0 - l.y)).epsilon(1e-6));
  const dem::EnergyLedger e = w.energy();
  CHECK(e.lost == Approx(l.energy).epsilon(1e-12));
  // The resting disc's contact spring carries leapfrog's O(dt^2) oscillation (~1e-8 J here).
  CHECK(std::fabs(e.balance()) < 1e-7 * std::max(e.scale(), e_start));
  // Retired for good: it stays where it was, with no contacts, and forces no more rebuilds (the
  // disc in the box is at rest); the resting disc is untouched.
  const double xl = w.discs.x[i], yl = w.discs.y[i];
  const std::int64_t rebuilds = w.rebuilds();
  w.run(5000);
  CHECK(w.discs.x[at(w, 1)] == xl);
  CHECK(w.discs.y[at(w, 1)] == yl);
  CHECK(w.rebuilds() == rebuilds);
  CHECK(w.lost.size() == 1);
  CHECK(w.discs.fixed[at(w, 0)] == 0);
  CHECK(w.discs.y[at(w, 0)] == Approx(0.01).margin(1e-4));
}

TEST_CASE("a bonded pair thrown out is retired with its bond, together: lost, not broken", "[dem][domain][bonds]") {
  dem::World w;
  const auto mat = add_material(w, 2700, 1e7, 1e7, 0.5);
  add_disc(w, 0.0, 0.0, 0.01, mat, 0.0, -2.0);
  add_disc(w, 0.02, 0.0, 0.01, mat, 0.0, -2.05);  // slightly faster: the bond vibrates
  // kn A = 1e10 x 0.01 = 1e8 N/m on m* = 0.42 kg: omega = 1.5e4 rad/s, omega dt = 0.015.
  w.bonds.add(0, 1, 1e10, 1e10, 1e12, 1e12, 0.5, 3);
  w.settings.gravity = {0.0, -kG};
  w.settings.dt = 1e-6;
  w.settings.domain = {-1.0, 1.0, -0.1, 1.0};
  w.initialize();
  w.run(200000);  // 0.2 s: both below y = -0.1 by t = 0.045 s
  REQUIRE(w.lost.size() == 2);
  // The first to cross waited for its partner (it was bonded to a disc inside): one retirement.
  CHECK(w.lost[0].step == w.lost[1].step);
  CHECK(w.bonds.count(dem::BondBreak::Lost) == 1);
  CHECK(w.bonds.intact() == 0);
  CHECK(w.bond_events.empty());  // no break was recorded
  CHECK(w.lost[0].bonds + w.lost[1].bonds == 1);
  const dem::EnergyLedger e = w.energy();
  CHECK(e.kinetic == 0.0);
  CHECK(e.bond_strain == 0.0);
  CHECK(e.bond_break == 0.0);
  CHECK(e.lost == Approx(w.lost[0].energy + w.lost[1].energy).epsilon(1e-12));
  // Booked at the rebuild, the pair's kinetic energy is at the step's end and its bond's at the
  // step's start: they differ by the energy the vibration moves in one step, at most
  // omega dt E_vib, E_vib = 1/2 m* dv^2 = 5.3e-4 J: 8e-6 J, 2e-6 of the 3.5 J scale.
  CHECK(std::fabs(e.balance()) < 1e-5 * e.scale());
}

TEST_CASE("the domain's rules hold in a random gas, with restarts from checkpoints between steps", "[dem][domain][checkpoint]") {
  // The documented rules, as a reference model checked after every step:
  //  - at a rebuild (positions x_build), a free disc outside the domain is retired unless it was
  //    touching something or bonded (it then waits for what it touches: Domain);
  //  - a lost disc never moves again and is listed once, in w.lost, with its tag;
  //  - fixed discs are never retired, wherever they are;
  //  - the ledger closes with `lost` in it.
  // And a run restarted from checkpoints at random steps follows the uninterrupted one bit for bit.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto make = [&](unsigned seed) {
    dem::World w;
    std::mt19937 r(seed);
    std::uniform_real_distribution<double> v(-1.0, 1.0);
    const auto mat = add_material(w, 2700, 1e6, 1e6, 0.3, 0.1, 0.1);
    for (int a = 0; a < 10; ++a)
      for (int b = 0; b < 10; ++b) add_disc(w, 0.03 * a, 0.03 * b, 0.01 * (1.0 + 0.2 * v(r)), mat, 2.0 * v(r), 2.0 * v(r));
    add_disc(w, 0.5, 0.5, 0.01, mat, 0.0, 0.0, true);  // fixed, outside the domain
    w.bonds.add(0, 1, 1e10, 1e10, 1e12, 1e12, 0.5, 1);
    w.bonds.add(10, 11, 1e10, 1e10, 1e12, 1e12, 0.5, 2);
    w.settings.gravity = {0.0, -kG};
    w.settings.dt = 2e-5;
    w.settings.domain = {-0.02, 0.3, -0.05, 0.32};
    w.initialize();
    return w;
  };
  const unsigned seed = 5;
  dem::World ref = make(seed);
  dem::World w = make(seed);
  const std::size_t n = w.discs.size();
  std::vector<double> lost_x(n, 0.0), lost_y(n, 0.0);
  std::vector<char> seen(n, 0);
  int restarts = 0, waited = 0;
  std::vector<char> connected(n + 1, 0);  // by user id: touching or bonded before the step
  struct Link {
    std::int64_t a, b;  // user ids; b = 0: a wall
  };
  std::vector<Link> links;  // the contacts and intact bonds before the step
  std::vector<char> was_lost(n + 1, 0);
  for (int s = 0; s < 6000; ++s) {
    std::fill(connected.begin(), connected.end(), 0);
    links.clear();
    for (const dem::ContactView& c : w.contacts()) {
      connected[static_cast<std::size_t>(c.i)] = 1;
      if (!c.wall) connected[static_cast<std::size_t>(c.j)] = 1;
      links.push_back({c.i, c.wall ? 0 : c.j});
    }
    for (std::size_t b = 0; b < w.bonds.size(); ++b)
      if (w.bonds.state[b] == 0) {
        const std::int64_t a = w.bonds.tag_a[b] + 1, c = w.bonds.tag_b[b] + 1;  // ids are tags + 1 (helpers.hpp)
        connected[static_cast<std::size_t>(a)] = connected[static_cast<std::size_t>(c)] = 1;
        links.push_back({a, c});
      }
    for (std::size_t i = 0; i < n; ++i) was_lost[static_cast<std::size_t>(w.discs.id[i])] = w.discs.fixed[i] == dem::kLostDisc;
    const std::int64_t rebuilds = w.rebuilds();
    ref.step();
    w.step();
    const bool rebuilt = w.rebuilds() != rebuilds;
    // The converse: a disc retired in this step touched no wall, and whatever it touched or was
    // bonded to was retired with it.
    std::vector<char> now_lost(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
      now_lost[static_cast<std::size_t>(w.discs.id[i])] = w.discs.fixed[i] == dem::kLostDisc && !was_lost[static_cast<std::size_t>(w.discs.id[i])];
    for (const Link& l : links) {
      const bool la = now_lost[static_cast<std::size_t>(l.a)], lb = l.b > 0 && now_lost[static_cast<std::size_t>(l.b)];
      if (l.b == 0) REQUIRE(!la);
      else REQUIRE(la == lb);
    }
    if (u(rng) > 0.996) {  // about 24 restarts: checkpoint, a fresh world of the same scene, load
      std::stringstream ck;
      w.save(ck);
      w = make(seed);
      w.load(ck);
      ++restarts;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const int t = w.discs.tag[i];
      if (w.discs.fixed[i] == 1) continue;
      if (w.discs.fixed[i] == dem::kLostDisc) {
        if (!seen[static_cast<std::size_t>(t)]) {
          seen[static_cast<std::size_t>(t)] = 1;
          lost_x[static_cast<std::size_t>(t)] = w.discs.x[i];
          lost_y[static_cast<std::size_t>(t)] = w.discs.y[i];
        }
        REQUIRE(w.discs.x[i] == lost_x[static_cast<std::size_t>(t)]);
        REQUIRE(w.discs.y[i] == lost_y[static_cast<std::size_t>(t)]);
      } else if (rebuilt && !w.settings.domain.contains(w.discs.x_build[i], w.discs.y_build[i])) {
        REQUIRE(connected[static_cast<std::size_t>(w.discs.id[i])]);
        ++waited;
      }
    }
  }
  std::size_t lost_now = 0;
  for (std::size_t i = 0; i < n; ++i) lost_now += w.discs.fixed[i] == dem::kLostDisc;
  INFO(lost_now << " discs lost, " << restarts << " restarts, " << waited << " waits of a touching disc outside");
  CHECK(lost_now > 10);  // the test tests: many discs leave
  CHECK(lost_now < n - 10);
  CHECK(restarts > 5);
  CHECK(waited > 0);  // some discs outside did wait for what they touched
  REQUIRE(w.lost.size() == lost_now);
  for (const dem::LostDisc& l : w.lost) CHECK(seen[static_cast<std::size_t>(l.tag)]);
  CHECK(w.discs.fixed[at(w, static_cast<int>(n - 1))] == 1);  // the fixed disc stays fixed
  // Bit for bit with the uninterrupted run.
  REQUIRE(ref.lost.size() == w.lost.size());
  for (std::size_t k = 0; k < w.lost.size(); ++k) {
    CHECK(ref.lost[k].tag == w.lost[k].tag);
    CHECK(ref.lost[k].step == w.lost[k].step);
    CHECK(ref.lost[k].energy == w.lost[k].energy);
  }
  for (std::size_t i = 0; i < n; ++i) {
    CHECK(ref.discs.x[i] == w.discs.x[i]);
    CHECK(ref.discs.vy[i] == w.discs.vy[i]);
  }
  const dem::EnergyLedger e = w.energy();
  CHECK(e.lost > 0.0);
  CHECK(e.lost == ref.energy().lost);
  // Each collision carries leapfrog's energy error of order (omega dt)^2 = (sqrt(1e6 / 0.42) x
  // 2e-5)^2 = 9.4e-4 of its energy, dashpots and friction booked by the trapezoid (test_energy.cpp);
  // a retired disc that touches nothing is booked exactly. Measured 1.06e-3 of the scale
  // over the 6,000 steps, with the restarts; the bound is twice that.
  CHECK(std::fabs(e.balance()) < 2e-3 * e.scale());
}

TEST_CASE("domain set-ups that cannot work are refused", "[dem][domain]") {
  auto world = [](double x, bool fixed) {
    dem::World w;
    const auto mat = add_material(w, 2700, 1e7, 1e7, 0.5);
    add_disc(w, x, 0.0, 0.01, mat, 0.0, 0.0, fixed);
    w.settings.dt = 1e-5;
    w.settings.domain = {-1.0, 1.0, -1.0, 1.0};
    return w;
  };
  dem::World out = world(2.0, false);
  CHECK_THROWS_WITH(out.initialize(), Catch::Contains("disc 1 at (2.000000, 0.000000) m: outside the domain"));
  dem::World fixed_out = world(2.0, true);
  CHECK_NOTHROW(fixed_out.initialize());  // a fixed disc may be anywhere
  dem::World inverted = world(0.0, false);
  inverted.settings.domain.xhi = -2.0;
  CHECK_THROWS_WITH(inverted.initialize(), Catch::Contains("domain: needs xlo < xhi"));
  dem::World nan = world(0.0, false);
  nan.settings.domain.ylo = std::nan("");
  CHECK_THROWS(nan.initialize());
}

namespace {
// A frictionless base wall from x = 0 to 1 m; the domain ends at x = 0.5. The disc slides at
// 1 m/s: outside the domain from t = 0.05 s, it touches the wall until it tips off its end
// (t ~ 0.56 s).
dem::World disc_sliding_past_the_domain() {
  dem::World w;
  const auto mat = add_material(w, 2700, 1e7, 1e7, 0.0);
  add_disc(w, 0.45, 0.01, 0.01, mat, 1.0, 0.0);
  add_wall(w, {0.0, 0.0}, {1.0, 0.0}, 1e7, 1e7, 0.0);
  w.settings.gravity = {0.0, -kG};
  w.settings.dt = 1e-5;
  w.settings.domain = {-0.1, 0.5, -0.5, 1.0};
  w.initialize();
  return w;
}
}  // namespace

TEST_CASE("a disc sliding on a wall past the domain waits until it leaves the wall, then is retired", "[dem][domain]") {
  // Retired only once off the wall: a wall force is not taken away from a disc.
  dem::World w = disc_sliding_past_the_domain();
  w.run(30000);  // t = 0.3 s: at x = 0.75 m, on the wall
  CHECK(w.discs.x[0] == Approx(0.75).epsilon(1e-6));
  CHECK(w.discs.fixed[0] == 0);
  CHECK(w.lost.empty());
  CHECK(w.active_wall_contacts() == 1);
  w.run(70000);  // t = 1.0 s: it left the wall at 0.56 s and fell
  REQUIRE(w.lost.size() == 1);
  CHECK(w.discs.fixed[0] == dem::kLostDisc);
  CHECK(w.lost[0].x > 1.0);
}

TEST_CASE("a periodic dimension is not bounded by the domain; clump members and waiting discs are not refused", "[dem][domain][clumps]") {
  // Periodic in x with a domain of the same x range: a disc crossing the cell's edge wraps and is
  // not retired (between rebuilds it is past the edge by up to half the skin).
  dem::World p;
  const auto mat = add_material(p, 2700, 1e7, 1e7, 0.5);
  add_disc(p, 0.09, 0.05, 0.005, mat, 2.0, 0.0);
  p.cell.px = true;
  p.cell.xlo = 0.0;
  p.cell.xhi = 0.1;
  p.settings.dt = 1e-5;
  p.settings.domain = {0.0, 0.1, 0.0, 0.1};
  p.initialize();
  p.run(2000);  // 0.02 s at 2 m/s: crosses x = 0.1 four times
  CHECK(p.lost.empty());
  CHECK(p.discs.fixed[0] == 0);
  // A clump member may start outside the domain: clump members are never retired.
  dem::World c;
  const auto mc = add_material(c, 2700, 1e7, 1e7, 0.5);
  add_disc(c, 2.0, 0.0, 0.01, mc);
  add_disc(c, 2.02, 0.0, 0.01, mc);
  c.clumps.add(7, {0, 1});
  c.settings.dt = 1e-5;
  c.settings.domain = {-1.0, 1.0, -1.0, 1.0};
  CHECK_NOTHROW(c.initialize());
  // A reconfigure while a leaving disc waits (outside, still touching a wall) is not refused.
  dem::World s = disc_sliding_past_the_domain();
  s.run(20000);
  REQUIRE(s.discs.x[0] > 0.5);
  CHECK_NOTHROW(s.reconfigure());
}
