// The registered contact law (contact_law.hpp: Hooke normal, Coulomb tangential, viscous
// dashpots, EPSD rolling) driven by the law tester (law_tester.hpp) along prescribed paths,
// without a World, against closed forms; and the mixing rules its sub-models declare.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "dem/material.hpp"
#include "dem/walls.hpp"
#include "helpers.hpp"
#include "law_tester.hpp"

using namespace ts;
using ts::test::LawTester;

namespace {

dem::Material material(double kn, double ks, double mu, double zn = 0.0, double zs = 0.0, double mu_r = 0.0) {
  dem::Material m = ts::test::material(2700.0, kn, ks, mu, zn, zs);
  m.rolling_friction = mu_r;
  return m;
}

dem::ContactParams params(const dem::Material& m) {
  return dem::ContactLaw::mix(m, m, dem::StiffnessMode::Contact);
}

}  // namespace

TEST_CASE("law tester, linear law: f_n = k_n delta, no tension, stored k_n delta^2 / 2", "[dem][law]") {
  // Hooke normal spring (Cundall & Strack 1979): along loading to delta_max, unloading and
  // separation the push is k_n delta (0 apart, never a pull), and the path's work equals the
  // stored energy k_n delta^2 / 2 exactly (the trapezoid is exact for a linear force).
  const double kn = 2e7, dmax = 1e-4, dt = 1e-6;
  LawTester law(params(material(kn, kn, 0.5)), 0.005);
  const int n = 1000;
  double worst_force = 0.0, worst_energy = 0.0;
  for (int k = 1; k <= 3 * n; ++k) {
    // 0 -> dmax -> -dmax / 2 (apart for the last sixth)
    const double delta = k <= n ? dmax * k / n : dmax * (1.0 - 1.5 * (k - n) / (2.0 * n));
    const auto& r = law.step(delta, 0.0, 0.0, dt);
    const double expected = delta > 0.0 ? kn * delta : 0.0;
    worst_force = std::max(worst_force, std::fabs(r.push - expected));
    if (delta > 0.0) {
      worst_energy = std::max({worst_energy, std::fabs(law.stored() - 0.5 * kn * delta * delta),
                               std::fabs(law.work() - 0.5 * kn * delta * delta)});
    }
    CHECK(r.push >= 0.0);
  }
  CHECK(worst_force <= 1e-12 * kn * dmax);
  CHECK(worst_energy <= 1e-12 * 0.5 * kn * dmax * dmax);
  CHECK(law.stored() == 0.0);
  CHECK(law.dissipated() == 0.0);
}

TEST_CASE("law tester, linear law: shear slope k_s, Coulomb limit mu f_n, unloading, slip dissipation",
          "[dem][law]") {
  // At a fixed overlap (f_n = k_n delta0) slip forward by u1 = 3 mu f_n / k_s, then back by 2 u1.
  // Incremental shear spring capped by Coulomb (PFC linear model): F_s = -k_s u until
  // |F_s| = mu f_n, plateau -mu f_n; on reversal it unloads with slope k_s to +mu f_n. The
  // dissipation is mu f_n times the plastic slip 2 u1; the stored energy is
  // k_n delta0^2 / 2 + F_s^2 / (2 k_s).
  const double kn = 2e7, ks = 1e7, mu = 0.6, delta0 = 5e-5, dt = 1e-6;
  LawTester law(params(material(kn, ks, mu)), 0.005);
  law.step(delta0, 0.0, 0.0, dt);  // load normally first
  const double work0 = law.work();
  const double fn = kn * delta0, cap = mu * fn, u1 = 3.0 * cap / ks;
  const int n = 3000;
  double u = 0.0, worst = 0.0, worst_stored = 0.0;
  for (int k = 0; k < 3 * n; ++k) {
    const double vs = (k < n ? u1 : -u1) / (n * dt);
    u += vs * dt;
    const auto& r = law.step(delta0, vs, 0.0, dt);
    const double expected = k < n ? std::max(-ks * u, -cap) : std::min(-cap + ks * (u1 - u), cap);
    worst = std::max(worst, std::fabs(r.shear - expected));
    worst_stored = std::max(worst_stored, std::fabs(law.stored() - (0.5 * kn * delta0 * delta0 +
                                                                    expected * expected / (2.0 * ks))));
    CHECK(std::fabs(r.shear) <= cap * (1.0 + 1e-15));
  }
  CHECK(worst < 1e-10 * cap);
  CHECK(worst_stored < 1e-10 * 0.5 * kn * delta0 * delta0);
  // Trapezoidal booking is exact on the plateaus; the step entering one books half a step's
  // slip by the trapezoid: 2 steps of slip out of ~6000 plastic ones, tolerance 1e-3.
  CHECK(law.friction() == Approx(cap * 2.0 * u1).epsilon(1e-3));
  // And the books close exactly: the path's work is the stored energy plus the dissipation.
  CHECK(law.work() - work0 == Approx(law.stored() - 0.5 * kn * delta0 * delta0 + law.dissipated()).epsilon(1e-9));
}

TEST_CASE("law tester, linear law: dashpot restitution e = exp(-pi zeta / sqrt(1 - zeta^2))", "[dem][law]") {
  // Linear spring-dashpot c = 2 zeta sqrt(m* k_n), the dashpot force unclipped, the contact ends
  // when the overlap returns to zero: e = exp(-pi zeta / sqrt(1 - zeta^2)), duration
  // t_c = pi / (omega0 sqrt(1 - zeta^2)), omega0 = sqrt(k_n / m*) (e.g. Schwager & Poeschel 2007).
  // The dashpot sees the half-step velocity (leapfrog), an O(dt) error: at t_c/10000 it is
  // at most 2.1e-4 (zeta = 0.6); tolerance 1e-3. The energy the dashpot books is the kinetic
  // energy lost, m* v0^2 (1 - e^2) / 2, to the same order.
  const double kn = 1e6, mstar = 0.5 * 2700 * M_PI * 0.01 * 0.01, v0 = 0.5;
  const double omega0 = std::sqrt(kn / mstar);
  for (double zeta : {0.0, 0.1, 0.3, 0.6}) {
    CAPTURE(zeta);
    LawTester law(params(material(kn, kn, 0.5, zeta, 0.0)), 0.005, mstar);
    const double tc = M_PI / (omega0 * std::sqrt(1.0 - zeta * zeta));
    const auto rebound = law.impact(v0, tc / 10000, mstar);
    const double e = std::exp(-M_PI * zeta / std::sqrt(1.0 - zeta * zeta));
    CHECK(rebound.restitution == Approx(e).epsilon(1e-3));
    CHECK(rebound.duration == Approx(tc).epsilon(1e-3));
    CHECK(law.viscous() == Approx(0.5 * mstar * v0 * v0 * (1.0 - e * e)).margin(2e-3 * 0.5 * mstar * v0 * v0));
  }
}

TEST_CASE("law tester, rolling law: slope k_r = c_r k_n mu_r^2 R*^2, limit mu_r R* f_n, stored M^2/2k_r",
          "[dem][law][rolling]") {
  // EPSD rolling (Ai, Chen, Rotter & Ooi 2011) through the whole law at a fixed overlap: rotate
  // by theta1 = 3 M_max / k_r and back by 2 theta1. M = -k_r theta up to |M| = mu_r R* f_n, then
  // plateau; unloading with slope k_r; dissipation M_max times the plastic rotation 2 theta1.
  const double kn = 1e7, mu_r = 0.1, R1 = 0.004, R2 = 0.006, delta0 = 2e-5, dt = 1e-4;
  const double reff = R1 * R2 / (R1 + R2);
  dem::Material m = material(kn, kn, 0.5, 0.0, 0.0, mu_r);
  LawTester law(params(m), reff);
  law.step(delta0, 0.0, 0.0, dt);
  const double fn = kn * delta0;
  const double kr = 2.25 * kn * mu_r * mu_r * reff * reff;
  const double M_max = mu_r * reff * fn, theta1 = 3.0 * M_max / kr;
  const int n = 3000;
  double theta = 0.0, worst = 0.0, worst_stored = 0.0;
  for (int k = 0; k < 3 * n; ++k) {
    const double spin = (k < n ? theta1 : -theta1) / (n * dt);
    theta += spin * dt;
    const auto& r = law.step(delta0, 0.0, spin, dt);
    const double expected = k < n ? std::max(-kr * theta, -M_max) : std::min(-M_max + kr * (theta1 - theta), M_max);
    worst = std::max(worst, std::fabs(r.moment - expected));
    worst_stored = std::max(worst_stored, std::fabs(law.stored() - (0.5 * kn * delta0 * delta0 +
                                                                    expected * expected / (2.0 * kr))));
  }
  CHECK(worst < 1e-10 * M_max);
  CHECK(worst_stored < 1e-10 * 0.5 * kn * delta0 * delta0);
  CHECK(law.rolling() == Approx(M_max * 2.0 * theta1).epsilon(1e-3));
  CHECK(law.last().moment == Approx(M_max).epsilon(1e-12));
  // The stable-step estimate takes k_r as a moment spring.
  CHECK(dem::ContactLaw::step_stiffness(params(m), reff).rotational == Approx(kr).epsilon(1e-14));
}

TEST_CASE("law tester: along a random path in contact the law's books close", "[dem][law]") {
  // Whatever the path (random overlap, slip and spin, every sub-model on, slip and rolling
  // plateaus reached and left), the path's work equals the change in stored energy plus the
  // dissipation booked by friction, dashpots and rolling (Woo's energy tracker), to round-off:
  // the ledger's promise for one contact.
  dem::Material m = material(2e7, 1e7, 0.4, 0.3, 0.2, 0.05);
  const double reff = 0.003, mstar = 0.2, dt = 1e-6, d0 = 4e-5;
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    LawTester law(params(m), reff, mstar);
    law.step(d0, 0.0, 0.0, dt);
    const double e0 = law.stored(), w0 = law.work(), q0 = law.dissipated();
    double delta = d0, scale = e0;
    for (int k = 0; k < 2000; ++k) {
      delta = std::clamp(delta + 2e-7 * u(rng), 0.2 * d0, 2.0 * d0);
      law.step(delta, 0.5 * (u(rng) + 0.3), 3000.0 * (u(rng) + 0.3), dt);
      scale = std::max({scale, law.stored(), std::fabs(law.dissipated())});
    }
    CHECK(std::fabs((law.work() - w0) - (law.stored() - e0 + law.dissipated() - q0)) < 1e-10 * scale);
    CHECK(law.friction() > 0.0);  // the plateaus were reached
    CHECK(law.rolling() > 0.0);
  }
}

TEST_CASE("contact coefficients mix as their sub-models declare", "[dem][law]") {
  // README rules: friction and rolling friction min; damping ratios and c_r the mean; stiffness
  // min ("contact") or in series ("ball"). A wall: its own k ("contact") or in series, min
  // friction, its own damping ratios and rolling friction or else the disc's, the disc's c_r.
  dem::Material a = material(1e7, 4e6, 0.3, 0.1, 0.2, 0.05), b = material(3e7, 6e6, 0.7, 0.3, 0.4, 0.02);
  a.rolling_stiffness = 2.0;
  b.rolling_stiffness = 3.0;
  const auto c = dem::ContactLaw::mix(a, b, dem::StiffnessMode::Contact);
  CHECK(c.normal.kn == 1e7);
  CHECK(c.tangential.ks == 4e6);
  CHECK(c.tangential.mu == 0.3);
  CHECK(c.damping.zn == Approx(0.2));
  CHECK(c.damping.zs == Approx(0.3));
  CHECK(c.rolling.mu_r == 0.02);
  CHECK(c.rolling.c_r == 2.5);
  const auto ball = dem::ContactLaw::mix(a, b, dem::StiffnessMode::Ball);
  CHECK(ball.normal.kn == Approx(1e7 * 3e7 / 4e7));
  CHECK(ball.tangential.ks == Approx(4e6 * 6e6 / 1e7));

  dem::Wall w;
  w.kn = 5e7;
  w.ks = 2e7;
  w.friction = 0.5;
  auto cw = dem::ContactLaw::mix(w, a, dem::StiffnessMode::Contact);
  CHECK(cw.normal.kn == 5e7);
  CHECK(cw.tangential.ks == 2e7);
  CHECK(cw.tangential.mu == 0.3);
  CHECK(cw.damping.zn == 0.1);  // not given on the wall: the disc's
  CHECK(cw.damping.zs == 0.2);
  CHECK(cw.rolling.mu_r == 0.05);
  CHECK(cw.rolling.c_r == 2.0);
  w.normal_damping_ratio = 0.6;
  w.rolling_friction = 0.0;  // given: a smooth-rolling wall
  cw = dem::ContactLaw::mix(w, a, dem::StiffnessMode::Ball);
  CHECK(cw.normal.kn == Approx(5e7 * 1e7 / 6e7));
  CHECK(cw.damping.zn == 0.6);
  CHECK(cw.rolling.mu_r == 0.0);
  CHECK(dem::ContactLaw::optional_in_use(cw) == dem::ContactLaw::kDamped);
}
