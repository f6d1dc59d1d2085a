// Single-contact physics against closed forms.
#include <catch2/catch.hpp>

#include <cmath>

#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

TEST_CASE("free fall is exact under constant gravity", "[dem][kinematics]") {
  // y(t) = y0 + v0 t - g t^2 / 2. Velocity Verlet integrates a constant force exactly, so the
  // only error is round-off: tolerance 1e-12 relative.
  dem::World w;
  auto m = add_material(w, 2700, 1e8, 1e8, 0.5);
  add_disc(w, 0.0, 10.0, 0.01, m, 0.3, 2.0);
  w.settings.gravity = {0.0, -9.81};
  w.settings.dt = 1e-4;
  w.initialize();
  w.run(10000);
  const double t = w.time();
  REQUIRE(t == Approx(1.0).epsilon(1e-12));
  const std::size_t i = at(w, 0);
  CHECK(w.discs.y[i] == Approx(10.0 + 2.0 * t - 0.5 * 9.81 * t * t).epsilon(1e-12));
  CHECK(w.discs.x[i] == Approx(0.3 * t).epsilon(1e-12));
  double vx, vy, om;
  w.sync_velocity(i, vx, vy, om);
  CHECK(vy == Approx(2.0 - 9.81 * t).epsilon(1e-12));
}

namespace {

struct Impact {
  double duration = 0.0;
  double restitution = 0.0;
};

// Two equal discs approach head-on at +-v; measures contact duration and restitution.
Impact two_disc_impact(double zeta, dem::StiffnessMode mode, double dt_fraction = 1.0 / 1000) {
  dem::World w;
  const double k = 1e6, r = 0.01, v = 0.5;
  auto mat = add_material(w, 2700, k, k, 0.0, zeta, 0.0);
  add_disc(w, -r - 1e-4, 0.0, r, mat, v, 0.0);
  add_disc(w, r + 1e-4, 0.0, r, mat, -v, 0.0);
  w.settings.stiffness_mode = mode;
  const double m = 2700 * M_PI * r * r;
  const double k_contact = mode == dem::StiffnessMode::Ball ? k / 2 : k;
  const double tc = M_PI * std::sqrt(0.5 * m / k_contact);
  w.settings.dt = tc * dt_fraction;
  w.initialize();
  double t_start = -1, t_end = -1;
  for (int s = 0; s < 20 * static_cast<int>(1.0 / dt_fraction) && t_end < 0; ++s) {
    w.step();
    if (w.active_contacts() > 0 && t_start < 0) t_start = w.time();
    if (w.active_contacts() == 0 && t_start >= 0) t_end = w.time();
  }
  double v0x, v0y, om;
  w.sync_velocity(at(w, 0), v0x, v0y, om);
  double v1x, v1y;
  w.sync_velocity(at(w, 1), v1x, v1y, om);
  return {t_end - t_start, (v1x - v0x) / (2 * v)};
}

}  // namespace

TEST_CASE("two-disc normal impact: duration and restitution", "[dem][contact]") {
  const double k = 1e6, r = 0.01;
  const double m = 2700 * M_PI * r * r;
  SECTION("undamped: t_c = pi sqrt(m*/k), e = 1") {
    // Linear spring, reduced mass m* = m/2 (Cundall & Strack 1979; Chung & Ooi 2011). The
    // contact is detected one step late at each end: tolerance 3 dt = 0.3 %.
    Impact im = two_disc_impact(0.0, dem::StiffnessMode::Contact);
    CHECK(im.duration == Approx(M_PI * std::sqrt(0.5 * m / k)).epsilon(3e-3));
    // Leapfrog is symplectic: the rebound speed matches to O(dt^2).
    CHECK(im.restitution == Approx(1.0).epsilon(1e-4));
  }
  SECTION("dashpot: e = exp(-pi zeta / sqrt(1 - zeta^2))") {
    // Linear spring-dashpot, contact ends when the overlap returns to zero (no force clipping).
    // The dashpot sees the half-step velocity (PFC practice) and the contact end is found to
    // one step, so the error falls with dt: measured 5e-3 at t_c/1000, 4e-4 at t_c/4000 for
    // zeta = 0.6. At t_c/4000 the tolerance is 2e-3.
    for (double zeta : {0.1, 0.3, 0.6}) {
      Impact im = two_disc_impact(zeta, dem::StiffnessMode::Contact, 1.0 / 4000);
      const double e = std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta));
      // Damped duration pi / (omega0 sqrt(1 - zeta^2)).
      const double tc = M_PI * std::sqrt(0.5 * m / k) / std::sqrt(1 - zeta * zeta);
      CHECK(im.restitution == Approx(e).epsilon(2e-3));
      CHECK(im.duration == Approx(tc).epsilon(2e-3));
    }
  }
  SECTION("ball mode: contact stiffness kA kB/(kA + kB) = k/2") {
    Impact im = two_disc_impact(0.0, dem::StiffnessMode::Ball);
    CHECK(im.duration == Approx(M_PI * std::sqrt(0.5 * m / (k / 2))).epsilon(3e-3));
  }
}

TEST_CASE("local damping against a wall: e = sqrt((1 - a)/(1 + a))", "[dem][damping]") {
  // Loading stiffness k(1 + a), unloading k(1 - a) (numerics.md section 7.1; Cundall 1987).
  for (double alpha : {0.1, 0.3, 0.7}) {
    dem::World w;
    const double k = 1e6, r = 0.01, v = 0.5;
    auto mat = add_material(w, 2700, k, k, 0.0);
    add_wall(w, {-1, 0}, {1, 0}, k, k, 0.0);
    add_disc(w, 0.0, r + 1e-4, r, mat, 0.0, -v);
    w.settings.local_damping = alpha;
    const double m = 2700 * M_PI * r * r;
    w.settings.dt = M_PI * std::sqrt(m / k) / 2000;
    w.initialize();
    for (int s = 0; s < 20000; ++s) {
      w.step();
      if (w.discs.y[at(w, 0)] > r + 1e-4) break;
    }
    double vx, vy, om;
    w.sync_velocity(at(w, 0), vx, vy, om);
    CHECK(vy / v == Approx(std::sqrt((1 - alpha) / (1 + alpha))).epsilon(2e-3));
  }
}

namespace {

// Disc resting on an incline of angle theta (a wall); returns the mean acceleration along the
// slope and the spin rate change, measured by least squares over [0.05 s, 0.25 s].
void incline(double theta, double mu, double& accel, double& spin_accel) {
  dem::World w;
  const double k = 1e7, r = 0.02, g = 9.81;
  auto mat = add_material(w, 2700, k, k, mu);
  const dem::Vec2 e{std::cos(theta), -std::sin(theta)};  // downhill direction
  const dem::Vec2 n{std::sin(theta), std::cos(theta)};   // outward normal
  add_wall(w, -5.0 * e, 5.0 * e, k, k, mu);
  const double m = 2700 * M_PI * r * r;
  const double gap = r - m * g * std::cos(theta) / k;  // static overlap
  const dem::Vec2 c = gap * n;
  add_disc(w, c.x, c.y, r, mat);
  w.settings.gravity = {0.0, -g};
  w.settings.dt = 2e-5;
  w.initialize();
  double st = 0, sv = 0, stt = 0, stv = 0, sw = 0, stw = 0;
  int count = 0;
  while (w.time() < 0.25) {
    w.step();
    if (w.time() < 0.05) continue;
    double vx, vy, om;
    w.sync_velocity(at(w, 0), vx, vy, om);
    const double t = w.time(), v = vx * e.x + vy * e.y;
    st += t;
    sv += v;
    stt += t * t;
    stv += t * v;
    sw += om;
    stw += t * om;
    ++count;
  }
  const double den = count * stt - st * st;
  accel = (count * stv - st * sv) / den;
  spin_accel = (count * stw - st * sw) / den;
}

}  // namespace

TEST_CASE("disc on an incline rolls or slides", "[dem][friction]") {
  const double g = 9.81, r = 0.02;
  SECTION("rolls without slip when tan(theta) <= 3 mu: a = (2/3) g sin(theta)") {
    // Rigid disc rolling: a = g sin(theta) / (1 + I/(m r^2)) = (2/3) g sin(theta). The
    // tangential spring oscillates about the rolling solution: tolerance 1 %.
    const double theta = 20.0 * M_PI / 180.0;
    double a, alpha;
    incline(theta, 0.5, a, alpha);
    CHECK(a == Approx(2.0 / 3.0 * g * std::sin(theta)).epsilon(1e-2));
    CHECK(std::fabs(alpha) * r == Approx(a).epsilon(1e-2));  // rolling: r * omega-dot = a
  }
  SECTION("slides when tan(theta) > 3 mu: a = g (sin(theta) - mu cos(theta))") {
    const double theta = 30.0 * M_PI / 180.0, mu = 0.1;
    double a, alpha;
    incline(theta, mu, a, alpha);
    CHECK(a == Approx(g * (std::sin(theta) - mu * std::cos(theta))).epsilon(1e-2));
    // Spin-up by the friction torque: omega-dot = 2 mu g cos(theta) / r.
    CHECK(std::fabs(alpha) == Approx(2 * mu * g * std::cos(theta) / r).epsilon(1e-2));
  }
}

TEST_CASE("oblique impact on a wall in gross sliding", "[dem][friction]") {
  // Rigid-body impulse solution (Chung & Ooi 2011, tests 4-6; dem_anchors.md section 6): with
  // e = 1 and v_t/v_n >= 3 mu (1 + e) the disc slides throughout; v_t' = v_t - mu (1+e) v_n and
  // |omega'| = 2 mu (1 + e) v_n / R. The contact is always sliding so the shear spring plays no
  // part. The DEM lever arm is R - overlap/2 (PFC contact point), so the spin falls short of
  // the rigid formula by about half the peak overlap ratio, v_n sqrt(m/k) / (2R) = 0.5 % at this
  // stiffness: tolerance 1 %.
  dem::World w;
  const double k = 1e8, r = 0.01, mu = 0.1, vn = 1.0, vt = 1.0;
  auto mat = add_material(w, 2700, k, k, mu);
  add_wall(w, {-1, 0}, {1, 0}, k, k, mu);
  add_disc(w, 0.0, r + 1e-4, r, mat, vt, -vn);
  const double m = 2700 * M_PI * r * r;
  w.settings.dt = M_PI * std::sqrt(m / k) / 2000;
  w.initialize();
  for (int s = 0; s < 20000; ++s) {
    w.step();
    if (w.discs.y[at(w, 0)] > r + 1e-4) break;
  }
  double vx, vy, om;
  w.sync_velocity(at(w, 0), vx, vy, om);
  CHECK(vy == Approx(vn).epsilon(1e-3));
  CHECK(vx == Approx(vt - mu * 2 * vn).epsilon(5e-3));
  CHECK(std::fabs(om) == Approx(2 * mu * 2 * vn / r).epsilon(1e-2));
  CHECK(om < 0.0);  // friction at the bottom, moving right: clockwise spin
}

TEST_CASE("a settled column's wall reactions equal its weight", "[dem][statics]") {
  // Static equilibrium: the floor and side walls together carry sum(m g) (Yade checkWeight).
  // Residual motion after settling with heavy local damping leaves < 1e-4 of the weight.
  dem::World w;
  const double r = 0.01;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  add_wall(w, {-0.03, 0}, {0.03, 0}, 1e6, 1e6, 0.5);
  add_wall(w, {0.03, 0}, {0.03, 0.5}, 1e6, 1e6, 0.5);
  add_wall(w, {-0.03, 0.5}, {-0.03, 0}, 1e6, 1e6, 0.5);
  double weight = 0.0;
  for (int k = 0; k < 12; ++k) {
    const double rr = r * (0.8 + 0.03 * (k % 5));
    add_disc(w, (k % 2 ? 0.012 : -0.012), 0.015 + 0.025 * k, rr, mat);
    weight += 2700 * M_PI * rr * rr * 9.81;
  }
  w.settings.gravity = {0.0, -9.81};
  w.settings.local_damping = 0.7;
  w.initialize();
  w.run(60000);
  double fy = 0.0;
  for (const dem::Wall& wall : w.walls) fy += wall.force.y;
  // Force on walls is the discs' push: downward, equal to the weight.
  CHECK(-fy == Approx(weight).epsilon(1e-4));
  // Every wall contact is counted once: no disc has two contacts with one wall's vertex.
  CHECK(w.active_wall_contacts() >= 2);
}

TEST_CASE("walls: a shared vertex is counted once", "[dem][walls]") {
  const double r = 0.01, k = 1e6;
  SECTION("disc over the junction of two collinear walls") {
    // Resting exactly above the shared vertex, and slightly beside it: one contact carries
    // the weight either way (no double count through the other wall's end point).
    for (double x0 : {0.0, 0.002, -0.003}) {
      dem::World w;
      auto mat = add_material(w, 2700, k, k, 0.5);
      add_wall(w, {-0.1, 0}, {0.0, 0}, k, k, 0.5);
      add_wall(w, {0.0, 0}, {0.1, 0}, k, k, 0.5);
      add_disc(w, x0, r - 0.0005, r, mat);
      w.initialize();
      CHECK(w.active_wall_contacts() == 1);
      double fy = 0;
      for (auto& wall : w.walls) fy += wall.force.y;
      CHECK(-fy == Approx(k * 0.0005).epsilon(1e-12));
    }
  }
  SECTION("disc at a convex corner touches the vertex once") {
    dem::World w;
    auto mat = add_material(w, 2700, k, k, 0.5);
    add_wall(w, {-0.1, 0}, {0.0, 0}, k, k, 0.5);
    add_wall(w, {0.0, 0}, {0.0, -0.1}, k, k, 0.5);
    const double d = r - 0.0005;
    add_disc(w, d / std::sqrt(2.0), d / std::sqrt(2.0), r, mat);
    w.initialize();
    CHECK(w.active_wall_contacts() == 1);
    const dem::Vec2 f = w.walls[0].force + w.walls[1].force;
    CHECK(std::hypot(f.x, f.y) == Approx(k * 0.0005).epsilon(1e-9));
  }
}

TEST_CASE("wall force splits onto its end points by the linear shape functions", "[dem][walls]") {
  // F1 = (1 - xi) F, F2 = xi F: resultant and moment about the midpoint are preserved.
  dem::World w;
  const double r = 0.01, k = 1e6;
  auto mat = add_material(w, 2700, k, k, 0.5);
  add_wall(w, {0, 0}, {1, 0}, k, k, 0.5);
  add_disc(w, 0.25, r - 0.001, r, mat);
  w.initialize();
  const dem::Wall& wall = w.walls[0];
  CHECK(wall.force.y == Approx(-k * 0.001).epsilon(1e-12));
  CHECK(wall.force_p1.y == Approx(0.75 * wall.force.y).epsilon(1e-12));
  CHECK(wall.force_p2.y == Approx(0.25 * wall.force.y).epsilon(1e-12));
  // Moment of the resultant at x = 0.25 about the midpoint x = 0.5.
  CHECK(wall.moment == Approx(-0.25 * wall.force.y).epsilon(1e-12));
}

TEST_CASE("periodic cell: contacts act across the faces", "[dem][periodic]") {
  dem::World w;
  const double r = 0.01, k = 1e6;
  auto mat = add_material(w, 2700, k, k, 0.5);
  add_disc(w, 0.00975, 0.05, r, mat);  // near x = 0
  add_disc(w, 0.09025, 0.05, r, mat);  // near x = 0.1: centre distance 0.0195 across the face
  w.cell.px = true;
  w.cell.xlo = 0.0;
  w.cell.xhi = 0.1;
  w.initialize();
  REQUIRE(w.active_contacts() == 1);
  const double overlap = 2 * r - 0.0195;
  const std::size_t a = at(w, 0), b = at(w, 1);
  // Disc a is pushed to +x (its neighbour is its left image), b to -x.
  CHECK(w.discs.fx[a] == Approx(k * overlap).epsilon(1e-12));
  CHECK(w.discs.fx[b] == Approx(-k * overlap).epsilon(1e-12));
}

TEST_CASE("a fixed disc keeps its prescribed velocity and spin", "[dem][kinematics]") {
  dem::World w;
  auto mat = add_material(w, 2700, 1e6, 1e6, 0.5);
  const std::size_t i = add_disc(w, 0.0, 0.0, 0.01, mat, 0.2, -0.1, true);
  w.discs.omega[i] = 3.0;
  add_disc(w, 0.0195, 0.0, 0.01, mat);  // in contact, pushes back
  w.settings.gravity = {0.0, -9.81};
  w.settings.dt = 1e-5;
  w.initialize();
  w.run(1000);
  const std::size_t f = at(w, 0);
  CHECK(w.discs.vx[f] == 0.2);
  CHECK(w.discs.vy[f] == -0.1);
  CHECK(w.discs.omega[f] == 3.0);
  CHECK(w.discs.x[f] == Approx(0.2 * w.time()).epsilon(1e-12));
}

TEST_CASE("blow-up is detected and names the body", "[dem][robustness]") {
  dem::World w;
  auto mat = add_material(w, 2700, 1e9, 1e9, 0.5);
  add_disc(w, 0.0, 0.0, 0.01, mat, 5.0, 0.0);
  add_disc(w, 0.0205, 0.0, 0.01, mat, -5.0, 0.0);
  w.settings.dt = 1e-3;  // far above sqrt(m/k) ~ 3e-5 s
  w.initialize();
  try {
    w.run(100);
    FAIL("no blow-up detected");
  } catch (const dem::BlowUp& e) {
    const std::string msg = e.what();
    CHECK(msg.find("disc") != std::string::npos);
    CHECK(msg.find("time step") != std::string::npos);
  }
}

TEST_CASE("automatic time step follows sqrt(m/k)", "[dem][timestep]") {
  // dt = safety * min(sqrt(m / sum k), sqrt(I / sum k_s r^2)), with at least
  // min_coordination contacts assumed (PFC practice, numerics.md section 3.2).
  dem::World w;
  const double r = 0.01, k = 1e6;
  auto mat = add_material(w, 2700, k, k, 0.5);
  add_disc(w, 0.0, 0.0, r, mat);
  w.settings.min_coordination = 1;
  w.initialize();
  const double m = 2700 * M_PI * r * r;
  // Rotational: sqrt((m r^2/2) / (k r^2)) = sqrt(m / 2k) is the smaller.
  CHECK(w.dt_estimate() == Approx(std::sqrt(m / (2 * k))).epsilon(1e-12));
  CHECK(w.dt() == Approx(0.8 * std::sqrt(m / (2 * k))).epsilon(1e-12));
}

TEST_CASE("mass scaling reaches the target step", "[dem][timestep]") {
  dem::World w;
  auto mat = add_material(w, 2700, 1e8, 1e8, 0.5);
  add_disc(w, 0.0, 0.0, 0.005, mat);
  w.settings.mass_scaling = true;
  w.settings.mass_scaling_dt = 1e-4;
  w.initialize();
  CHECK(w.dt() == 1e-4);
  // The scaled inertial mass makes the step stable: dt / safety <= sqrt(m' / k_t).
  const double m_scaled = 1.0 / w.discs.inv_mass[0];
  CHECK(m_scaled > w.discs.mass[0]);
  CHECK(0.8 * std::sqrt(m_scaled / (4 * 1e8)) >= 1e-4 * (1 - 1e-12));
}
