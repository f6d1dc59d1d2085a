// Servo-controlled walls and the Love-Weber average stress.
#include <catch2/catch.hpp>

#include <cmath>

#include "dem/servo.hpp"
#include "dem/world.hpp"
#include "helpers.hpp"

using namespace ts;
using namespace ts::test;

namespace {

// A loose polydisperse packing in a box: left (0) and bottom (1) walls fixed, right (2) and
// top (3) walls servo-controlled to `stress` (their loaded length is the box's current size).
dem::World servo_box(double stress, double nudge = 0.0) {
  dem::World w;
  const double k = 1e7;
  auto mat = add_material(w, 2700, k, k, 0.5);
  const double L = 0.2;
  // Frictionless platens: wall friction would carry part of the load and make the stress
  // in the sample non-uniform.
  add_wall(w, {0.0, -0.1}, {0.0, 0.3}, k, k, 0.0);   // left
  add_wall(w, {-0.1, 0.0}, {0.3, 0.0}, k, k, 0.0);   // bottom
  add_wall(w, {L, -0.1}, {L, 0.3}, k, k, 0.0);       // right
  add_wall(w, {-0.1, L}, {0.3, L}, k, k, 0.0);       // top
  for (int a = 0; a < 15; ++a) {
    for (int b = 0; b < 15; ++b) {
      const double r = 0.0045 + 0.0015 * ((a * 7 + b * 3) % 5) / 4.0;
      add_disc(w, 0.0067 + 0.0128 * b + (a == 7 && b == 7 ? nudge : 0.0), 0.0067 + 0.0128 * a, r, mat);
    }
  }
  for (std::size_t wall : {std::size_t{2}, std::size_t{3}}) {
    dem::Servo s;
    s.wall_id = w.walls[wall].id;
    s.mode = dem::Servo::Mode::Stress;
    s.direction = wall == 2 ? dem::Vec2{-1.0, 0.0} : dem::Vec2{0.0, -1.0};
    s.stress = stress;
    s.max_speed = 0.2;
    s.span_a_id = w.walls[wall == 2 ? 1 : 0].id;  // right wall: distance bottom..top; top: left..right
    s.span_b_id = w.walls[wall == 2 ? 3 : 2].id;
    w.servos.push_back(s);
  }
  w.settings.local_damping = 0.7;
  w.initialize();
  return w;
}

}  // namespace

TEST_CASE("servo walls hold 10 kPa on a confined packing", "[dem][servo]") {
  // Numerics.md 3.5: gain 0.5 keeps the loop stable; the target must be met within 1 %.
  const double target = 10e3;
  dem::World w = servo_box(target);
  w.run(40000);
  REQUIRE(w.active_contacts() > 200);  // a packed sample (coordination > 1.8)
  for (const dem::Servo& s : w.servos) {
    INFO("servo on wall " << s.wall_id << ": " << s.measured << " Pa");
    CHECK(s.measured == Approx(target).epsilon(1e-2));
  }
  SECTION("Love-Weber stress of the whole packing equals the wall stress within 2 %") {
    // sigma_ij = -(1/A) sum_p sum_c (x_c - x_p)_i F_j (Love 1927; Weber 1966): for the whole
    // assembly in equilibrium it reduces to the boundary tractions.
    const double xr = w.walls[2].p1.x, yt = w.walls[3].p1.y;
    const dem::Stress2 s = dem::love_weber(w, 0.0, xr, 0.0, yt);
    CHECK(s.xx == Approx(w.servos[0].measured).epsilon(2e-2));
    CHECK(s.yy == Approx(w.servos[1].measured).epsilon(2e-2));
    // Moment equilibrium of the packing: the average stress is symmetric. (sigma_xy itself
    // need not vanish: frictionless platens only zero it on the boundary.)
    CHECK(std::fabs(s.xy - s.yx) < 0.02 * target);
  }
}

TEST_CASE("haversine servo target", "[dem][servo]") {
  // sigma(t) = smin + (smax - smin)(1 - cos 2 pi f t)/2: 420 kPa peak at 15 Hz by default.
  dem::Servo s;
  s.mode = dem::Servo::Mode::Haversine;
  s.stress_min = 10e3;
  s.stress_max = 420e3;
  s.frequency = 15.0;
  CHECK(s.target_at(0.0) == Approx(10e3));
  CHECK(s.target_at(1.0 / 30.0) == Approx(420e3));
  CHECK(s.target_at(1.0 / 60.0) == Approx(215e3));
  CHECK(s.target_at(1.0 / 15.0) == Approx(10e3));
}

TEST_CASE("servo follows a cyclic target on a packing", "[dem][servo]") {
  // The top servo cycles between 5 and 20 kPa at 5 Hz. The loop corrects half the error each
  // step and the target moves < 10 Pa per step, so the tracking error is the packing's own
  // dynamic noise (rearrangements). That noise is chaotic: moving one disc by 1e-13 m changes the
  // RMS error after the first cycle anywhere between 1.6 and 7.1 % of the 15 kPa range (eight
  // such runs: 236-1,067 Pa, mean 470 Pa), and so does a change of the floating-point rounding
  // elsewhere in the code. So: an ensemble of four runs, each within 10 % of the range and their
  // mean within 5 %.
  double sum_rms = 0.0;
  for (int k = 0; k < 4; ++k) {
    dem::World w = servo_box(5e3, 1e-12 * k);
    w.run(30000);  // consolidate at 5 kPa
    dem::Servo& top = w.servos[1];
    top.mode = dem::Servo::Mode::Haversine;
    top.stress_min = 5e3;
    top.stress_max = 20e3;
    top.frequency = 5.0;
    const double t0 = w.time();
    double sum2 = 0.0;
    int count = 0;
    while (w.time() < t0 + 0.4) {
      w.step();
      if (w.time() > t0 + 0.2) {
        // measured is read at the start of the step, against the target of that time.
        const double e = top.measured - top.target;
        sum2 += e * e;
        ++count;
      }
    }
    const double rms = std::sqrt(sum2 / count);
    INFO("run " << k << ": RMS tracking error " << rms << " Pa");
    CHECK(rms < 0.10 * 15e3);
    sum_rms += rms;
  }
  CHECK(sum_rms / 4.0 < 0.05 * 15e3);
}

namespace {
// A plate (wall 0, 0.2 m long, 5 kg/m) with no disc in reach, driven by the given servo mode.
dem::World free_plate(dem::Servo s) {
  dem::World w;
  auto mat = add_material(w, 2700, 1e7, 1e7, 0.5);
  add_disc(w, 0.0, -1.0, 0.01, mat, 0.0, 0.0, true);  // far away
  add_wall(w, {-0.1, 0.0}, {0.1, 0.0}, 1e7, 1e7, 0.5);
  s.wall_id = w.walls[0].id;
  s.direction = {0.0, -1.0};
  s.mass = 5.0;
  w.servos.push_back(s);
  return w;
}
}  // namespace

TEST_CASE("force-driven plate: m a = F(t) - push", "[dem][servo]") {
  // A plate of mass m with no discs in reach under a constant force: x = F t^2 / (2 m).
  dem::Servo s;
  s.mode = dem::Servo::Mode::Force;
  s.history_t = {0.0, 1.0};
  s.history_f = {10.0, 10.0};
  dem::World w = free_plate(s);
  w.settings.dt = 1e-4;
  w.initialize();
  w.run(1000);
  // Plate velocity is updated before the move (explicit Euler in v, then x): x_n = a dt^2 n(n+1)/2.
  const double a = 10.0 / 5.0, n = 1000, dt = 1e-4;
  CHECK(w.servos[0].displacement == Approx(a * dt * dt * n * (n + 1) / 2).epsilon(1e-9));
  CHECK(-w.walls[0].p1.y == Approx(a * dt * dt * n * (n + 1) / 2).epsilon(1e-9));
}

TEST_CASE("force-driven haversine plate: m a = sigma(t) L - push", "[dem][servo]") {
  // Free plate (no discs in reach), L = 0.2 m, m = 5 kg/m, sigma(t) = s0 + D (1 - cos wt) / 2:
  // x(t) = (L / m) [(s0 + D/2) t^2 / 2 + (D/2) (cos wt - 1) / w^2]. The plate's update (v, then x,
  // with the force at the step's start) is first order in dt: measured 4.9e-6 of x over 10,000
  // steps; tolerance 5e-5 (a force not times L, or a haversine off by a step, is far outside).
  dem::Servo s;
  s.mode = dem::Servo::Mode::ForceHaversine;
  s.stress_min = 10.0;
  s.stress_max = 420.0;
  s.frequency = 15.0;
  dem::World w = free_plate(s);
  const double dt = 1e-5;
  w.settings.dt = dt;
  w.initialize();
  const int n = 10000;  // 0.1 s, 1.5 cycles
  w.run(n);
  const double L = 0.2, m = 5.0, s0 = 10.0, D = 410.0, om = 2 * M_PI * 15.0, t = n * dt;
  const double x = (L / m) * ((s0 + D / 2) * t * t / 2 + (D / 2) * (std::cos(om * t) - 1) / (om * om));
  CHECK(w.servos[0].displacement == Approx(x).epsilon(5e-5));
  CHECK(-w.walls[0].p1.y == Approx(x).epsilon(5e-5));
  // The target is the haversine stress at the last step's start.
  CHECK(w.servos[0].target == Approx(s0 + D * (1 - std::cos(om * (t - dt))) / 2).epsilon(1e-9));
}

TEST_CASE("a slow servo holds the cycle-mean stress and does not follow each pulse", "[dem][servo]") {
  // The top platen cycles 5-20 kPa at 5 Hz; the side (right) wall holds 10 kPa. A per-step side
  // servo follows each pulse: its measured stress stays at the target while the wall moves with
  // the pulse. A slow one (at most 0.5 mm/s, acting on the stress averaged with a 0.2 s time
  // constant) keeps its position through a pulse, so the side stress swings with the load, while
  // its mean over whole cycles still comes to the target within 3 % (the controller's full-speed
  // band is 10 %: servo.hpp).
  auto run = [](double slow_speed) {
    dem::World w = servo_box(10e3);
    w.run(30000);  // consolidate at 10 kPa
    dem::Servo& side = w.servos[0];
    side.slow_speed = slow_speed;
    side.average_time = 0.2;
    dem::Servo& top = w.servos[1];
    top.mode = dem::Servo::Mode::Haversine;
    top.stress_min = 5e3;
    top.stress_max = 20e3;
    top.frequency = 5.0;
    top.t0 = w.time();
    const double t0 = w.time();
    struct Out {
      double mean = 0.0, lo = 1e300, hi = -1e300, x_lo = 1e300, x_hi = -1e300;
    } o;
    int n = 0;
    while (w.time() < t0 + 6.0) {
      w.step();
      if (w.time() > t0 + 5.6) {  // the last two cycles
        o.mean += side.measured;
        ++n;
        o.lo = std::min(o.lo, side.measured), o.hi = std::max(o.hi, side.measured);
        o.x_lo = std::min(o.x_lo, side.displacement), o.x_hi = std::max(o.x_hi, side.displacement);
      }
    }
    o.mean /= n;
    return o;
  };
  const auto fast = run(0.0), slow = run(5e-4);
  INFO("per step: mean " << fast.mean << " Pa, range " << fast.lo << ".." << fast.hi << ", wall travel " << fast.x_hi - fast.x_lo);
  INFO("slow: mean " << slow.mean << " Pa, range " << slow.lo << ".." << slow.hi << ", wall travel " << slow.x_hi - slow.x_lo);
  CHECK(slow.mean == Approx(10e3).epsilon(0.03));
  CHECK(fast.hi - fast.lo < 0.3 * (slow.hi - slow.lo));   // the slow wall's stress swings with the load
  CHECK(fast.x_hi - fast.x_lo > slow.x_hi - slow.x_lo);  // and the per-step wall moves more
}
