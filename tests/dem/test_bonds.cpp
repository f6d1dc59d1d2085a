// Parallel bonds against closed forms (Potyondy & Cundall 2004; numerics.md section 7.3-7.4).
#include <catch2/catch.hpp>

#include <cmath>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

constexpr double kBondK = 6.25e10;   // N/m^3, seed paper Table 1 (PFC reading)
constexpr double kSigma = 5.78e6;    // Pa

struct Pair {
  dem::World w;
  std::size_t a = 0, b = 0;
};

// Two touching discs of radius r, both fixed (their motion is prescribed), bonded with
// radius multiplier 0.5. The linear contact is negligible (k = 1 N/m).
Pair bonded_pair(double r, double sigma_c, double tau_c) {
  Pair p;
  auto mat = add_material(p.w, 2700, 1.0, 1.0, 0.0);
  p.a = add_disc(p.w, 0.0, 0.0, r, mat, 0.0, 0.0, true);
  p.b = add_disc(p.w, 2 * r, 0.0, r, mat, 0.0, 0.0, true);
  p.w.bonds.add(0, 1, kBondK, kBondK, sigma_c, tau_c, 0.5, 7);
  p.w.settings.dt = 1e-6;
  return p;
}

}  // namespace

TEST_CASE("bond breaks in pure tension at sigma_c A", "[dem][bonds]") {
  // 2D: R = 0.5 r, A = 2 R t. F_break = sigma_c A. The pull rate adds kn A v dt = 0.06 % of
  // the break force per step: tolerance 0.5 %.
  const double r = 0.01, R = 0.5 * r, A = 2 * R;
  Pair p = bonded_pair(r, kSigma, 10 * kSigma);
  p.w.discs.vx[p.b] = 0.01;  // pulled apart
  p.w.initialize();
  double peak = 0.0;
  while (p.w.bond_events.empty() && p.w.step_index() < 100000) {
    p.w.step();
    peak = std::max(peak, -p.w.discs.fx[at(p.w, 1)]);
  }
  REQUIRE(p.w.bond_events.size() == 1);
  CHECK(p.w.bond_events[0].mode == dem::BondBreak::Tension);
  CHECK(p.w.bond_events[0].grain == 7);
  CHECK(peak == Approx(kSigma * A).epsilon(5e-3));
  CHECK(p.w.bonds.intact() == 0);
}

TEST_CASE("bond breaks in pure bending at sigma_c I / R", "[dem][bonds]") {
  // Counter-rotating discs: relative rotation 2 omega, no shear displacement at the contact
  // point. M_break = sigma_c I / R with I = (2/3) R^3 t.
  const double r = 0.01, R = 0.5 * r, I = 2.0 / 3.0 * R * R * R;
  Pair p = bonded_pair(r, kSigma, 10 * kSigma);
  p.w.discs.omega[p.a] = -0.5;
  p.w.discs.omega[p.b] = 0.5;
  p.w.initialize();
  double peak = 0.0;
  while (p.w.bond_events.empty() && p.w.step_index() < 200000) {
    p.w.step();
    peak = std::max(peak, std::fabs(p.w.discs.moment[at(p.w, 1)]));
  }
  REQUIRE(p.w.bond_events.size() == 1);
  CHECK(p.w.bond_events[0].mode == dem::BondBreak::Tension);  // bending breaks the edge in tension
  CHECK(peak == Approx(kSigma * I / R).epsilon(5e-3));
}

TEST_CASE("bond breaks in shear at tau_c A", "[dem][bonds]") {
  // Disc B slides tangentially without spin: F_s = ks A dU_s until tau_c A. The geometric
  // tension from the rotation of the normal is (dU)^2/(2 d) kn A ~ 0.2 % of the break force.
  const double r = 0.01, R = 0.5 * r, A = 2 * R;
  const double tau_c = 0.5 * kSigma;
  Pair p = bonded_pair(r, 10 * kSigma, tau_c);
  p.w.discs.vy[p.b] = 0.01;
  p.w.initialize();
  double peak = 0.0;
  while (p.w.bond_events.empty() && p.w.step_index() < 100000) {
    p.w.step();
    peak = std::max(peak, std::fabs(p.w.discs.fy[at(p.w, 1)]));
  }
  REQUIRE(p.w.bond_events.size() == 1);
  CHECK(p.w.bond_events[0].mode == dem::BondBreak::Shear);
  CHECK(peak == Approx(tau_c * A).epsilon(1e-2));
}

TEST_CASE("Mohr-Coulomb bond strength: compression raises the shear strength", "[dem][bonds]") {
  // tau_c = c - (Fn/A) tan(phi) (PFC 5 linearpbond). Under a compressive Fn the shear break
  // force exceeds c A by |Fn| tan(phi).
  const double r = 0.01, R = 0.5 * r, A = 2 * R, c = 0.5 * kSigma, phi = 30.0;
  Pair p = bonded_pair(r, 10 * kSigma, c);
  p.w.bonds.friction_deg[0] = phi;
  p.w.bonds.fn[0] = -0.5 * c * A;  // pre-compressed bond
  p.w.discs.vy[p.b] = 0.01;
  p.w.initialize();
  double peak = 0.0;
  while (p.w.bond_events.empty() && p.w.step_index() < 100000) {
    p.w.step();
    peak = std::max(peak, std::fabs(p.w.bonds.fs[0]));
  }
  REQUIRE(p.w.bond_events.size() == 1);
  CHECK(p.w.bond_events[0].mode == dem::BondBreak::Shear);
  CHECK(peak == Approx(c * A + 0.5 * c * A * std::tan(phi * M_PI / 180.0)).epsilon(1e-2));
}

TEST_CASE("bonded chain cantilever deflects as the discrete beam formula", "[dem][bonds]") {
  // n + 1 discs at spacing l = 2r, disc 0 fixed, tip load P: the discrete chain gives
  //   delta = (P l^2 / (kn I)) (n^3/3 - n/12) + n P / (ks A)
  // (numerics.md section 7.4; its continuum limit is P L^3/(3 EI) with EI = kn I l).
  // Linear contact stiffness ~ 0 (1 N/m). Settled with local damping; tolerance 2 %.
  dem::World w;
  const double r = 0.01, R = 0.5 * r, A = 2 * R, I = 2.0 / 3.0 * R * R * R, l = 2 * r;
  const int n = 10;
  auto mat = add_material(w, 2700, 1.0, 1.0, 0.0);
  for (int k = 0; k <= n; ++k) add_disc(w, k * l, 0.0, r, mat, 0.0, 0.0, k == 0);
  for (int k = 0; k < n; ++k) w.bonds.add(k, k + 1, kBondK, kBondK, 1e12, 1e12, 0.5, 0);
  const double P = 1.0;
  w.discs.ext_fy[static_cast<std::size_t>(n)] = -P;
  w.settings.local_damping = 0.7;
  w.initialize();
  w.run(200000);
  const double expected = P * l * l / (kBondK * I) * (n * n * n / 3.0 - n / 12.0) +
                          n * P / (kBondK * A);
  CHECK(-w.discs.y[at(w, n)] == Approx(expected).epsilon(2e-2));
  CHECK(w.bond_events.empty());
}

TEST_CASE("bond strain energy is part of the ledger", "[dem][bonds][energy]") {
  // A bonded pair vibrating freely: kinetic + bond strain is conserved (no dissipation), to
  // the leapfrog's O(dt^2) oscillation.
  dem::World w;
  auto mat = add_material(w, 2700, 1.0, 1.0, 0.0);
  const double r = 0.01;
  add_disc(w, 0.0, 0.0, r, mat, -0.01, 0.02);
  add_disc(w, 2 * r, 0.0, r, mat, 0.01, -0.02);
  w.discs.omega[0] = 1.0;
  w.bonds.add(0, 1, kBondK, kBondK, 1e12, 1e12, 0.5, 0);
  w.settings.dt = 2e-7;
  w.initialize();
  const double e0 = w.energy().kinetic + w.energy().bond_strain;
  double worst = 0.0;
  for (int s = 0; s < 20000; ++s) {
    w.step();
    const dem::EnergyLedger e = w.energy();
    worst = std::max(worst, std::fabs(e.balance()) / e0);
  }
  CHECK(worst < 1e-3);
}

TEST_CASE("a bond created between moving discs is stress-free at step 0", "[dem][bonds]") {
  // Bonds and shear springs are created stress-free (bonds.hpp): the force pass of
  // initialize() integrates no increment; the first step then adds exactly one,
  // F_n = kn A v dt (tension), F_s = -ks A v_s dt, M = -kn I (omega_B - omega_A) dt.
  const double r = 0.01, R = 0.5 * r, A = 2 * R, I = 2.0 / 3.0 * R * R * R, dt = 1e-6;
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  add_disc(w, 0.0, 0.0, r, mat, -0.3, 0.0);
  add_disc(w, 2 * r - 1e-5, 0.0, r, mat, 0.3, 0.2);  // slightly overlapping: a linear contact too
  w.discs.omega[0] = 2.0;
  w.discs.omega[1] = -1.0;
  w.bonds.add(0, 1, kBondK, kBondK, 1e12, 1e12, 0.5, 0);
  w.settings.dt = dt;
  w.initialize();
  CHECK(w.bonds.fn[0] == 0.0);
  CHECK(w.bonds.fs[0] == 0.0);
  CHECK(w.bonds.moment[0] == 0.0);
  const auto contacts = w.contacts();
  REQUIRE(contacts.size() == 1);
  CHECK(contacts[0].fs == 0.0);
  // One step: the increment of the half-step velocities (the first half kick changes them by
  // O(dt F/m), a relative 1e-3 of the values here: tolerance 1 %).
  w.step();
  CHECK(w.bonds.fn[0] == Approx(kBondK * A * 0.6 * dt).epsilon(1e-2));
  CHECK(w.bonds.moment[0] == Approx(-kBondK * I * (-3.0) * dt).epsilon(1e-2));
}

TEST_CASE("bond break events carry their forces and the bending share", "[dem][bonds]") {
  // Pure bending (counter-rotating discs): sigma comes from |M| R / I alone, so the bending
  // share is 1 and the event's moment is the break moment sigma_c I / R; a pull-out has share 0.
  const double r = 0.01, R = 0.5 * r, I = 2.0 / 3.0 * R * R * R, A = 2 * R;
  {
    Pair p = bonded_pair(r, kSigma, 10 * kSigma);
    p.w.discs.omega[p.a] = -0.5;
    p.w.discs.omega[p.b] = 0.5;
    p.w.initialize();
    while (p.w.bond_events.empty() && p.w.step_index() < 200000) p.w.step();
    REQUIRE(p.w.bond_events.size() == 1);
    const dem::BondEvent& e = p.w.bond_events[0];
    CHECK(e.bending_share == Approx(1.0).margin(1e-9));
    // The break step overshoots the strength by one increment (kn I 2 omega dt ~ 0.1 %).
    CHECK(std::fabs(e.moment) == Approx(kSigma * I / R).epsilon(2e-3));
    CHECK(std::fabs(e.fn) < 1e-9 * kSigma * A);
  }
  {
    Pair p = bonded_pair(r, kSigma, 10 * kSigma);
    p.w.discs.vx[p.b] = 0.01;
    p.w.initialize();
    while (p.w.bond_events.empty() && p.w.step_index() < 100000) p.w.step();
    REQUIRE(p.w.bond_events.size() == 1);
    const dem::BondEvent& e = p.w.bond_events[0];
    CHECK(e.bending_share == Approx(0.0).margin(1e-9));
    CHECK(e.fn == Approx(kSigma * A).epsilon(2e-3));
  }
}
