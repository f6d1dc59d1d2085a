// FE subgrade (offline/fem) against closed forms: patch test, oedometer, strip load on a deep
// layer, one Mohr-Coulomb element in plane-strain compression, the return mapping itself, 1D
// waves meeting a dashpot and a fixed boundary. (Prandtl's footing: fem_prandtl test.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include <omp.h>

#include "fem/material.hpp"
#include "fem/model.hpp"

using namespace ts::fem;

namespace {
constexpr double kPi = 3.14159265358979323846;

Material elastic() {
  Material m;
  m.model = Material::Model::Elastic;
  return m;  // E = 45 MPa, nu = 0.32, rho = 1850 (seed paper)
}

double yield(const Material& m, std::array<double, 3> s) {
  std::sort(s.begin(), s.end(), std::greater<>());
  const double sp = std::sin(m.friction_deg * kPi / 180.0), cp = std::cos(m.friction_deg * kPi / 180.0);
  return (s[0] - s[2]) + (s[0] + s[2]) * sp - 2.0 * m.cohesion * cp;
}
}  // namespace

TEST_CASE("patch test: a linear displacement field gives exactly constant stress on a distorted mesh", "[fem]") {
  Mesh mesh = rectangle(1.0, 1.0, 4, 4);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-0.08, 0.08);
  for (std::size_t i = 0; i < mesh.x.size(); ++i) {
    const bool boundary = mesh.x[i] == 0.0 || mesh.x[i] == 1.0 || mesh.y[i] == 0.0 || mesh.y[i] == 1.0;
    if (!boundary) {
      mesh.x[i] += d(rng);
      mesh.y[i] += d(rng);
    }
  }
  const Material mat = elastic();
  Model m(mesh, mat);
  // u = A x + b with exx = 1e-4, eyy = -3e-4, gxy = 2e-4.
  const double exx = 1e-4, eyy = -3e-4, gxy = 2e-4;
  std::vector<double> dux(m.nodes()), duy(m.nodes());
  for (std::size_t i = 0; i < m.nodes(); ++i) {
    dux[i] = exx * mesh.x[i] + 0.5 * gxy * mesh.y[i] + 1e-3;
    duy[i] = 0.5 * gxy * mesh.x[i] + eyy * mesh.y[i] - 2e-3;
  }
  m.strain_from_displacement(dux, duy);
  const double K = mat.bulk(), G = mat.shear();
  const double l = K - 2 * G / 3, dd = K + 4 * G / 3;
  const double sxx = dd * exx + l * eyy, syy = l * exx + dd * eyy, sxy = G * gxy, szz = l * (exx + eyy);
  // 1e-10: the strain is a sum of four nodal terms through a distorted Jacobian; round-off is
  // ~1e-15 relative, so this leaves five orders for the accumulation and no room for a wrong
  // B-bar (which would err by O(1) on a distorted element).
  for (const StressPoint& p : m.gauss_points()) {
    CHECK(p.s[0] == Approx(sxx).epsilon(1e-10));
    CHECK(p.s[1] == Approx(syy).epsilon(1e-10));
    CHECK(p.s[2] == Approx(sxy).epsilon(1e-10));
    CHECK(p.s[3] == Approx(szz).epsilon(1e-10));
  }
  // Interior nodes are in equilibrium to round-off (force scale |s| x element size ~ 1e3 N).
  const std::vector<double>& fx = m.soil_fx();
  const std::vector<double>& fy = m.soil_fy();
  for (std::size_t i = 0; i < m.nodes(); ++i) {
    const bool boundary = i < 5 || i >= 20 || i % 5 == 0 || i % 5 == 4;
    if (boundary) continue;
    CHECK(std::fabs(fx[i]) < 1e-8 * std::fabs(sxx));
    CHECK(std::fabs(fy[i]) < 1e-8 * std::fabs(syy));
  }
}

TEST_CASE("oedometer: settlement = p H / M and K0 = nu / (1 - nu)", "[fem]") {
  // Weightless column, roller sides, fixed base, 100 kPa on the top: 1D compression,
  // eps = p / M with M = K + 4G/3 = 64.4 MPa for the seed paper's E = 45 MPa, nu = 0.32.
  Model m(rectangle(0.5, 1.0, 2, 10), elastic());
  m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Fixed);
  Load l;
  l.x0 = 0.0;
  l.x1 = 0.5;
  l.value = 100e3;
  l.time = Load::Time::Constant;
  m.add_load(l);
  const double dt = m.stable_dt();
  const std::int64_t steps = m.solve_static(0.8, 1e-9, 200000, dt);
  INFO("static steps " << steps);
  const double M = m.material().constrained();
  CHECK(M == Approx(64.4e6).epsilon(1e-3));  // numerics.md section 7 quotes M to 3 figures
  // Converged to an unbalanced ratio of 1e-9: 1e-6 relative is far above what remains.
  CHECK(m.load_settlement(0) == Approx(100e3 * 1.0 / M).epsilon(1e-6));
  for (std::size_t e = 0; e < m.elements(); ++e) {
    const auto s = m.element_stress(e);
    CHECK(s[1] == Approx(-100e3).epsilon(1e-6));
    CHECK(s[0] / s[1] == Approx(0.32 / 0.68).epsilon(1e-6));
    CHECK(s[3] / s[1] == Approx(0.32 / 0.68).epsilon(1e-6));
  }
}

TEST_CASE("a pressure on a side edge: lateral 1D compression u = p W / M", "[fem]") {
  // The oedometer turned on its side: roller top, bottom and left, 50 kPa on the right edge.
  Model m(rectangle(1.0, 0.5, 10, 2), elastic());
  m.set_edges(EdgeBc::Roller, EdgeBc::Free, EdgeBc::Roller, EdgeBc::Roller);
  Load l;
  l.edge = Load::Edge::Right;
  l.x0 = 0.0;
  l.x1 = 0.5;  // y from 0 to 0.5
  l.value = 50e3;
  l.time = Load::Time::Constant;
  m.add_load(l);
  m.solve_static(0.8, 1e-9, 200000, m.stable_dt());
  CHECK(m.load_settlement(0) == Approx(50e3 * 1.0 / m.material().constrained()).epsilon(1e-6));
  CHECK(m.load_force(0) == Approx(50e3 * 0.5).epsilon(1e-12));
  for (std::size_t e = 0; e < m.elements(); ++e) CHECK(m.element_stress(e)[0] == Approx(-50e3).epsilon(1e-6));
}

TEST_CASE("strip load on a deep elastic layer: sigma_z = (p/pi)[alpha + sin(alpha) cos(alpha + 2 delta)]", "[fem]") {
  // Half model (symmetry roller at x = 0) of a strip of half-width b = 1 m, p = 100 kPa, on a
  // layer 20 b wide and 20 b deep (fixed far boundaries), mesh graded toward the load. The
  // half-space solution (Poulos & Davis 1974, via numerics.md section 7) holds below the load
  // within 5 % at depths b to 4 b; the rigid base at 20 b changes it by under ~2 % there.
  const double b = 1.0, p = 100e3;
  Model m(rectangle(20.0, 20.0, 30, 30, 0.08, 0.08), elastic());
  m.set_edges(EdgeBc::Roller, EdgeBc::Fixed, EdgeBc::Fixed);
  Load l;
  l.x0 = 0.0;
  l.x1 = b;
  l.value = p;
  l.time = Load::Time::Constant;
  m.add_load(l);
  const std::int64_t steps = m.solve_static(0.8, 1e-7, 400000, m.stable_dt());
  INFO("static steps " << steps);
  int checked = 0;
  for (std::size_t e = 0; e < m.elements(); ++e) {
    const auto& nd = m.mesh().elements[e];
    double xc = 0, yc = 0;
    for (int a = 0; a < 4; ++a) {
      xc += 0.25 * m.mesh().x[nd[a]];
      yc += 0.25 * m.mesh().y[nd[a]];
    }
    const double z = 20.0 - yc;
    if (xc > 0.5 * b || z < b || z > 4 * b) continue;
    const double alpha = std::atan((xc + b) / z) - std::atan((xc - b) / z);
    const double delta = std::atan((xc - b) / z);
    const double sz = p / kPi * (alpha + std::sin(alpha) * std::cos(alpha + 2 * delta));
    INFO("x " << xc << " z " << z << ": FE " << -m.element_stress(e)[1] << " closed form " << sz);
    CHECK(-m.element_stress(e)[1] == Approx(sz).epsilon(0.05));
    ++checked;
  }
  CHECK(checked >= 4);
}

TEST_CASE("return mapping: every returned state is on or inside the yield surface", "[fem][plasticity]") {
  Material m;  // c = 17 kPa, phi = 14, psi = 4 (seed paper)
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-600e3, 150e3);
  int kinds[5] = {0, 0, 0, 0, 0};
  for (int t = 0; t < 20000; ++t) {
    std::array<double, 3> s = {u(rng), u(rng), u(rng)};
    const int k = return_principal(m, s);
    ++kinds[k];
    CHECK(yield(m, s) <= 1e-6 * (std::fabs(s[0]) + std::fabs(s[1]) + std::fabs(s[2]) + m.cohesion));
    CHECK(*std::max_element(s.begin(), s.end()) <= m.tension_limit() * (1 + 1e-12) + 1e-9);
  }
  // Every region of the return was exercised.
  CHECK(kinds[0] > 0);
  CHECK(kinds[1] > 0);
  CHECK(kinds[2] > 0);
  CHECK(kinds[3] + kinds[4] > 0);
  // Apex: a hydrostatic tension beyond c cot(phi) returns to it (68.2 kPa here).
  std::array<double, 3> s = {1e6, 1e6, 1e6};
  return_principal(m, s);
  CHECK(s[0] == Approx(17e3 / std::tan(14.0 * kPi / 180.0)).epsilon(1e-12));
  CHECK(s[0] == Approx(68.18e3).epsilon(1e-3));  // numerics.md section 5.3: 68.2 kPa (3 figures)
  // Tension cut-off at 0: no principal stress stays tensile.
  Material t = m;
  t.tension_cutoff = 0.0;
  std::array<double, 3> s2 = {50e3, -10e3, -200e3};
  return_principal(t, s2);
  CHECK(*std::max_element(s2.begin(), s2.end()) <= 1e-9);
}

TEST_CASE("one Mohr-Coulomb element in plane-strain compression: peak and plastic flow ratio", "[fem][plasticity]") {
  // Confinement s3 = 50 kPa on the right edge (and as initial stress), roller left and bottom,
  // top pushed down slowly. Peak (compression positive) s1 = s3 N_phi + 2 c sqrt(N_phi),
  // N_phi = (1 + sin phi) / (1 - sin phi); plastic strain ratio d e_xx^p / d e_yy^p = -N_psi
  // (numerics.md section 7, item 9).
  Material mat;
  const double s3 = 50e3;
  Model m(rectangle(1.0, 1.0, 1, 1), mat);
  m.set_edges(EdgeBc::Roller, EdgeBc::Free, EdgeBc::Roller);
  m.set_initial_stress({-s3, -s3, 0.0, -s3});
  Load l;
  l.type = Load::Type::Velocity;
  l.x0 = 0.0;
  l.x1 = 1.0;
  l.value = 1e-3;
  l.time = Load::Time::Constant;
  m.add_load(l);
  const double dt = m.stable_dt();
  const auto& right = m.mesh().right;
  std::array<double, 4> ep_at_yield{};
  bool yielded = false;
  double syy = 0.0;
  for (int k = 0; k < 200000; ++k) {
    for (int nd : right) m.add_force(nd, -s3 * 0.5, 0.0);
    m.step(dt, 0.8);
    syy = -m.element_stress(0)[1];
    if (!yielded && m.element_equivalent_plastic_strain(0) > 0.0) {
      yielded = true;
      ep_at_yield = m.element_plastic_strain(0);
    }
    if (m.load_settlement(0) > 0.01) break;
  }
  const double sp = std::sin(14.0 * kPi / 180.0), ss = std::sin(4.0 * kPi / 180.0);
  const double Nphi = (1 + sp) / (1 - sp), Npsi = (1 + ss) / (1 - ss);
  REQUIRE(yielded);
  // Perfect plasticity: the stress sits on the surface once yielding. The lateral stress is the
  // applied 50 kPa to within 5e-4 (local damping resists the slow lateral bulging), and the peak
  // follows from the lateral
  // stress actually reached to round-off.
  const double sxx = -m.element_stress(0)[0];
  CHECK(sxx == Approx(s3).epsilon(5e-4));
  CHECK(syy == Approx(sxx * Nphi + 2 * 17e3 * std::sqrt(Nphi)).epsilon(1e-9));
  CHECK(syy == Approx(s3 * Nphi + 2 * 17e3 * std::sqrt(Nphi)).epsilon(1e-3));
  const auto ep = m.element_plastic_strain(0);
  const double dxx = ep[0] - ep_at_yield[0], dyy = ep[1] - ep_at_yield[1];
  // On the main plane the return's plastic strain is D^-1 (Db) dgamma = b dgamma, b = (1 + sin psi,
  // 0, sin psi - 1): the ratio is exact up to round-off.
  CHECK(dxx / dyy == Approx(-Npsi).epsilon(1e-9));
  CHECK(std::fabs(ep[3]) < 1e-9 * std::fabs(dyy) + 1e-15);  // sigma_zz stays intermediate
}

namespace {
// A sin^2 traction pulse of amplitude 10 kPa on the top of a 1-element-wide, 200-element column
// (P: normal pulse, 20 m, 0.02 s, roller sides; S: tangential pulse, 12 m, 0.03 s, sides that
// move horizontally only), base viscous or fixed. Gauge at mid-height: the incident and the
// reflected velocity peaks, and the 1D impedance value P / (rho V) of the incident one.
struct Pulse {
  double incident, reflected, expected;
};
Pulse pulse(bool shear, EdgeBc base) {
  const double H = shear ? 12.0 : 20.0, T = shear ? 0.03 : 0.02, P = 10e3;
  Model m(rectangle(0.1, H, 1, 200), elastic());
  m.set_edges(shear ? EdgeBc::Free : EdgeBc::Roller, shear ? EdgeBc::Free : EdgeBc::Roller, base);
  m.activate_dashpots();
  if (shear) {
    for (const auto* side : {&m.mesh().left, &m.mesh().right})
      for (int nd : *side) m.set_fix(nd, base == EdgeBc::Fixed && nd == side->front() ? Fix::XY : Fix::Y);
  }
  const double dt = m.stable_dt(), V = shear ? m.material().vs() : m.material().vp();
  const std::size_t gauge = static_cast<std::size_t>(m.mesh().left[100]);
  const double t_ref = 1.5 * H / V;  // the reflection reaches the gauge
  Pulse r{0.0, 0.0, P / (m.material().density * V)};
  for (int k = 0; k * dt < t_ref + 2 * T + 0.02; ++k) {
    const double t = k * dt;
    const double p = t < T ? P * std::pow(std::sin(kPi * t / T), 2) : 0.0;
    for (int nd : m.mesh().top) m.add_force(nd, shear ? p * 0.05 : 0.0, shear ? 0.0 : -p * 0.05);
    m.step(dt, 0.0);
    const double v = std::fabs(shear ? m.vx()[gauge] : m.vy()[gauge]);
    double& peak = t < t_ref - 0.5 * T ? r.incident : r.reflected;
    peak = std::max(peak, v);
  }
  return r;
}
}  // namespace

TEST_CASE("a 1D S wave meets a dashpot base with under 5 % reflection and a fixed base with full", "[fem][waves]") {
  // The base dashpot's shear part rho V_s absorbs: R = (1 - beta)/(1 + beta) = 0; a fixed base
  // reflects fully, |R| = 1 (numerics.md section 7, item 12).
  for (EdgeBc base : {EdgeBc::Viscous, EdgeBc::Fixed}) {
    const Pulse r = pulse(true, base);
    // v = tau / (rho V_s) (1D impedance); 1 %: the mesh's dispersion at 40 elements per pulse and
    // the peak sampled once a step (measured 0.05 %).
    CHECK(r.incident == Approx(r.expected).epsilon(0.01));
    INFO((base == EdgeBc::Viscous ? "dashpot" : "fixed") << ": R = " << r.reflected / r.incident);
    if (base == EdgeBc::Viscous) CHECK(r.reflected / r.incident < 0.05);
    else CHECK(r.reflected / r.incident > 0.95);
  }
}

TEST_CASE("a 1D P wave meets a dashpot base with under 5 % reflection and a fixed base with full", "[fem][waves]") {
  // Lysmer-Kuhlemeyer dashpot c = rho V_p: R = (1 - beta)/(1 + beta) = 0; fixed base: the
  // velocity reflects inverted, |R| = 1 (numerics.md section 7, item 12).
  for (EdgeBc base : {EdgeBc::Viscous, EdgeBc::Fixed}) {
    const Pulse r = pulse(false, base);
    // v = P / (rho V_p); 1 %: the mesh's dispersion at 37 elements per pulse and the peak
    // sampled once a step (measured 0.15 %).
    CHECK(r.incident == Approx(r.expected).epsilon(0.01));
    INFO((base == EdgeBc::Viscous ? "dashpot" : "fixed") << ": R = " << r.reflected / r.incident);
    if (base == EdgeBc::Viscous) CHECK(r.reflected / r.incident < 0.05);
    else CHECK(r.reflected / r.incident > 0.95);
  }
}

namespace {
// Smooth rigid strip footing of half-width b = 1 m pushed down at 0.05 m/s (v / V_p ~ 3e-4)
// on a weightless layer (half model: symmetry roller at x = 0, far side roller, base fixed,
// 5 b x 2.5 b, 48 x 30 elements graded toward the footing), quasi-static by local damping 0.8,
// to a settlement of 0.04 b (the load has levelled off by 0.03 b). Returns the mean footing
// pressure over the plateau, over the driven nodes' tributary width (0.983 b on this mesh: no node
// lies at x = b). Measured on this mesh: phi = 14: 178.7 kPa (+1.4 %), phi = 0: 86.0 kPa (-1.6 %);
// over the nominal width b they read 175.8 and 84.6 kPa.
double prandtl(double c, double phi_deg, double psi_deg, double* settlement = nullptr) {
  Material mat;
  mat.cohesion = c;
  mat.friction_deg = phi_deg;
  mat.dilation_deg = psi_deg;
  mat.density = 1850.0;
  Model m(rectangle(5.0, 2.5, 48, 30, 0.2, 0.2), mat);
  m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Fixed);
  m.activate_dashpots();
  Load l;
  l.type = Load::Type::Velocity;
  l.x0 = 0.0;
  l.x1 = 1.0;
  l.value = 0.05;
  l.time = Load::Time::Constant;
  m.add_load(l);
  const double dt = m.stable_dt();
  // The limit load is the plateau: the mean pressure over settlements 0.03-0.04 b (the early
  // transient overshoot of the velocity-driven start is not a limit load).
  double sum = 0.0;
  int n = 0;
  while (m.load_settlement(0) < 0.04) {
    m.step(dt, 0.8);
    if (m.load_settlement(0) > 0.03) {
      sum += m.load_pressure(0);
      ++n;
    }
  }
  if (settlement) *settlement = m.load_settlement(0);
  return sum / n;
}
}  // namespace

TEST_CASE("Prandtl strip footing reaches q_u = c N_c within 5 %", "[fem][prandtl]") {
  // N_q = e^(pi tan phi) tan^2(45 + phi/2), N_c = (N_q - 1) cot phi (Prandtl 1920): phi = 14,
  // c = 17 kPa gives N_c = 10.37, q_u = 176 kPa; phi = 0 gives (2 + pi) c = 87.4 kPa.
  // Associated flow (psi = phi), as the closed form assumes.
  const double phi = 14.0 * kPi / 180.0;
  const double Nq = std::exp(kPi * std::tan(phi)) * std::pow(std::tan(kPi / 4 + phi / 2), 2);
  const double Nc = (Nq - 1) / std::tan(phi);
  CHECK(Nc == Approx(10.37).epsilon(1e-3));  // numerics.md section 7 item 10 quotes 10.37
  const double q14 = prandtl(17e3, 14.0, 14.0);
  const double q0 = prandtl(17e3, 0.0, 0.0);
  INFO("phi = 14: " << q14 << " Pa vs " << 17e3 * Nc << "; phi = 0: " << q0 << " vs " << (2 + kPi) * 17e3);
  CHECK(q14 == Approx(17e3 * Nc).epsilon(0.05));
  CHECK(q0 == Approx((2 + kPi) * 17e3).epsilon(0.05));
}

TEST_CASE("geostatic stage: sigma_v = rho g z, K0 = nu/(1 - nu), and a viscous base keeps its reactions", "[fem]") {
  // A column 0.5 m x 2 m under gravity, roller sides, viscous base (fixed while static). After
  // the static stage the base becomes dashpots holding the static reactions (FLAC practice):
  // the column must then stay put, not sink.
  Model m(rectangle(0.5, 2.0, 2, 16), elastic());
  m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Viscous);
  m.set_gravity(0.0, -9.81);
  const double dt = m.stable_dt();
  m.solve_static(0.8, 1e-9, 200000, dt);
  const double rho = m.material().density, K0 = 0.32 / 0.68;
  for (std::size_t e = 0; e < m.elements(); ++e) {
    const auto& nd = m.mesh().elements[e];
    const double yc = 0.25 * (m.mesh().y[nd[0]] + m.mesh().y[nd[1]] + m.mesh().y[nd[2]] + m.mesh().y[nd[3]]);
    const auto s = m.element_stress(e);
    // The element average of a linear stress is its centre value.
    CHECK(s[1] == Approx(-rho * 9.81 * (2.0 - yc)).epsilon(1e-6));
    CHECK(s[0] == Approx(K0 * s[1]).epsilon(1e-6));
  }
  std::vector<double> uy0 = m.uy();
  for (int k = 0; k < 5000; ++k) m.step(dt, 0.0);
  double drift = 0.0;
  for (std::size_t i = 0; i < m.nodes(); ++i) drift = std::max(drift, std::fabs(m.uy()[i] - uy0[i]));
  // The static displacement is ~ rho g H^2 / (2 M) = 0.56 mm; what is left after relaxing to a
  // ratio of 1e-9 moves the column by far less than a micrometre.
  CHECK(drift < 1e-7);
}

TEST_CASE("results do not depend on the thread count", "[fem][threads]") {
  // Element colouring: every node sums its element forces in the same order whatever the
  // number of threads, so 1 and 2 threads agree bit for bit (plastic strip load, 800 elements).
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    Model m(rectangle(1.0, 0.5, 40, 20, 0.5), Material{});
    m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Fixed);
    m.activate_dashpots();
    Load l;
    l.x0 = 0.4;
    l.x1 = 0.6;
    l.value = 300e3;
    l.ramp_time = 0.02;
    m.add_load(l);
    const double dt = m.stable_dt();
    for (int k = 0; k < 600; ++k) m.step(dt, 0.8);
    int plastic = 0;
    for (std::size_t e = 0; e < m.elements(); ++e) plastic += m.element_equivalent_plastic_strain(e) > 0.0;
    return std::make_pair(m.uy(), plastic);
  };
  const auto a = run(1), b = run(2);
  omp_set_num_threads(1);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);
  CHECK(a.second > 10);  // the plastic branch is exercised
}

TEST_CASE("roller_viscous sides: normal held, a rigid vertical motion decays at the shear-dashpot rate 2 Vs / W", "[fem][waves]") {
  // One column of elements (every node on a side), weightless, free top and base, both sides
  // roller_viscous: each node has mass rho (W/2) h_trib and tangential dashpot rho Vs h_trib, so the
  // column moves rigidly and M dv/dt = -C v with C/M = 2 Vs / W (Lysmer-Kuhlemeyer shear dashpot,
  // numerics.md 5.4). The semi-implicit update gives v_n = v0 ((1 - a)/(1 + a))^n, a = dt Vs / W,
  // which is exp(-2 Vs t / W) to O(a^2).
  const double W = 0.2;
  Model m(rectangle(W, 1.0, 1, 10), elastic());
  m.set_edges(EdgeBc::RollerViscous, EdgeBc::RollerViscous, EdgeBc::Free, EdgeBc::Free);
  m.set_gravity(0.0, 0.0);
  m.activate_dashpots();
  std::fill(m.vy().begin(), m.vy().end(), -0.01);
  std::fill(m.vx().begin(), m.vx().end(), 0.003);  // the rollers must stop this at once
  const double dt = 0.05 * m.stable_dt();  // a = dt Vs / W ~ 0.01: the decay spans many steps
  const int n = 100;
  for (int k = 0; k < n; ++k) m.step(dt, 0.0);
  const double a = dt * m.material().vs() / W;
  const double expected = -0.01 * std::pow((1 - a) / (1 + a), n);
  for (std::size_t i = 0; i < m.nodes(); ++i) {
    CHECK(m.vy()[i] == Approx(expected).epsilon(1e-9));
    CHECK(m.vx()[i] == 0.0);
  }
  CHECK(expected == Approx(-0.01 * std::exp(-2.0 * m.material().vs() * n * dt / W)).epsilon(1e-3));
  CHECK(expected > -0.01 * 0.5);  // the motion has decayed substantially: the test is not vacuous
}

TEST_CASE("energy ledger: a P pulse's work leaves through the dashpot base, the balance closes, no plastic work", "[fem][energy]") {
  // Elastic column, pressure pulse on top, viscous base. While the wave travels, work = kinetic +
  // strain; once it has left, the dashpot has taken it: dashpot / work -> 1 (R ~ 0, numerics.md
  // 5.4). The balance (kinetic + strain + dissipations - works): at rest it closes to round-off
  // (measured 2e-7 of the work); while the pulse (37 steps long) passes, the half-step timing of the
  // terms (kinetic at n + 1/2, strain at n + 1, works over v_mid) leaves O(dt / T): measured 1.9 %.
  Model m(rectangle(0.1, 4.0, 1, 160), elastic());
  m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Viscous);
  m.set_gravity(0.0, 0.0);
  m.activate_dashpots();
  Load l;
  l.x0 = 0.0;
  l.x1 = 0.1;
  l.value = 50e3;
  l.time = Load::Time::Pulse;
  l.pulse_duration = 0.004;
  m.add_load(l);
  m.reset_energy();
  const double dt = m.stable_dt();
  const double t_end = 0.004 + 2.5 * 4.0 / m.material().vp();
  double worst = 0.0, work_mid = 0.0, stored_mid = 0.0;
  while (m.time() < t_end) {
    m.step(dt, 0.0);
    const EnergyLedger e = m.energy();
    worst = std::max(worst, std::fabs(e.balance()));
    if (m.time() < 0.004 + 1.0 / m.material().vp()) {  // the pulse is inside the column
      work_mid = e.external_work;
      stored_mid = e.kinetic + e.strain + e.dashpot;
    }
  }
  const EnergyLedger e = m.energy();
  INFO("work " << e.external_work << " J/m, dashpot " << e.dashpot << ", kinetic " << e.kinetic << ", strain " << e.strain
               << ", worst balance " << worst << ", final " << e.balance());
  REQUIRE(e.external_work > 0.0);
  CHECK(e.plastic == 0.0);
  CHECK(std::fabs(e.balance()) < 1e-5 * e.external_work);
  CHECK(worst < 0.03 * e.external_work);
  CHECK(e.dashpot == Approx(e.external_work).epsilon(0.02));  // R < 5 % in amplitude: < 0.25 % in energy, plus what is left
  CHECK(stored_mid == Approx(work_mid).epsilon(0.01));  // mid-pulse: work = kinetic + strain + dashpot
}

TEST_CASE("energy ledger: a Mohr-Coulomb layer under a strip load books plastic work and closes", "[fem][energy][plasticity]") {
  // Half of a strip load (symmetry roller at x = 0) ramped to 0.85 of Prandtl's c N_c on a
  // weightless layer with local damping: the soil yields at the strip's edge but holds (bounded
  // plastic work > 0), and at rest work = strain + plastic + local damping + kinetic to 1e-4 of
  // the work (measured 8e-5); during the ramp the half-step timing leaves 1.0e-3 (measured).
  Material mat;
  mat.cohesion = 17e3;
  mat.friction_deg = 14.0;
  mat.dilation_deg = 4.0;
  Model m(rectangle(3.0, 1.5, 30, 15), mat);
  m.set_edges(EdgeBc::Roller, EdgeBc::Roller, EdgeBc::Fixed);
  m.set_gravity(0.0, 0.0);
  m.activate_dashpots();
  Load l;
  l.x0 = 0.0;
  l.x1 = 0.5;
  l.value = 0.85 * 17e3 * 10.37;
  l.time = Load::Time::Ramp;
  l.ramp_time = 0.5;
  m.add_load(l);
  m.reset_energy();
  const double dt = m.stable_dt();
  double worst = 0.0;
  while (m.time() < 0.8) {
    m.step(dt, 0.8);
    worst = std::max(worst, std::fabs(m.energy().balance()));
  }
  const EnergyLedger e = m.energy();
  INFO("work " << e.external_work << " J/m, strain " << e.strain << ", plastic " << e.plastic << ", local damping "
               << e.local_damping << ", kinetic " << e.kinetic << ", worst balance " << worst << ", final " << e.balance());
  REQUIRE(e.external_work > 0.0);
  CHECK(e.plastic > 1e-3 * e.external_work);
  CHECK(std::fabs(e.balance()) < 2e-4 * e.external_work);
  CHECK(worst < 3e-3 * e.external_work);
}
