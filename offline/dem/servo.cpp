#include "dem/servo.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/time_function.hpp"
#include "dem/world.hpp"

namespace ts::dem {

double Servo::target_at(double time) const {
  const double t = time - t0;
  switch (mode) {
    case Mode::Stress:
      return stress;
    case Mode::Haversine:
    case Mode::ForceHaversine:
      return stress_min + (stress_max - stress_min) * io::TimeFunction::haversine(frequency, cycles).at(t);
    case Mode::Force:
      return io::interpolate(history_t, history_f, t);
  }
  return 0.0;
}

void resolve_servo_walls(World& w) {
  auto index = [&](std::int64_t id, const char* what) {
    for (std::size_t k = 0; k < w.walls.size(); ++k)
      if (w.walls[k].id == id) return k;
    throw std::invalid_argument(std::string("servo: ") + what + " " + std::to_string(id) + ": no wall has this id");
  };
  for (Servo& s : w.servos) {
    s.wall_index = index(s.wall_id, "wall");
    s.span_a = s.span_b = -1;
    if (s.span_a_id >= 0 || s.span_b_id >= 0) {
      s.span_a = static_cast<std::int64_t>(index(s.span_a_id, "span wall"));
      s.span_b = static_cast<std::int64_t>(index(s.span_b_id, "span wall"));
    }
  }
}

void update_servos(World& w, std::vector<Servo>& servos) {
  const double dt = w.dt();
  for (Servo& s : servos) {
    Wall& wall = w.walls[s.wall_index];
    double length = norm(wall.p2 - wall.p1);
    if (s.span_a >= 0 && s.span_b >= 0) {
      const Wall& a = w.walls[static_cast<std::size_t>(s.span_a)];
      const Wall& b = w.walls[static_cast<std::size_t>(s.span_b)];
      const Vec2 tangent{-s.direction.y, s.direction.x};
      length = std::fabs(dot(0.5 * (b.p1 + b.p2) - 0.5 * (a.p1 + a.p2), tangent));
    }
    // The discs push the wall out of the sample: along -direction.
    const double push = -dot(wall.force, s.direction);
    s.measured = push / length;
    double v = 0.0;
    if (s.mode == Servo::Mode::Force || s.mode == Servo::Mode::ForceHaversine) {
      const double f = s.mode == Servo::Mode::Force ? s.target_at(w.time()) : s.target_at(w.time()) * length;
      s.target = f / length;
      s.measured_mean = s.measured;
      v = s.velocity + dt * (f - push) / s.mass;
    } else {
      s.target = s.target_at(w.time());
      const double contacts = std::max<double>(1.0, wall.contacts);
      const double k = std::max(wall.kn, 1e-300);
      if (s.slow_speed > 0.0) {
        s.measured_mean += std::min(1.0, s.average_time > 0.0 ? dt / s.average_time : 1.0) * (s.measured - s.measured_mean);
        const double scale = std::max(0.1 * std::fabs(s.target), 1e-300);
        v = std::min(s.slow_speed, s.max_speed) * std::clamp((s.target - s.measured_mean) / scale, -1.0, 1.0);
      } else {
        s.measured_mean = s.measured;
        const double G = s.gain * length / (k * contacts * dt);
        v = std::clamp(G * (s.target - s.measured), -s.max_speed, s.max_speed);
      }
    }
    s.velocity = v;
    s.displacement += v * dt;
    const Vec2 vel = v * s.direction;
    w.set_wall_nodes(s.wall_index, wall.p1, wall.p2, vel, vel);
  }
}

Stress2 love_weber(const World& w, double xmin, double xmax, double ymin, double ymax) {
  Stress2 s;
  const Discs& d = w.discs;
  auto in = [&](double x, double y) { return x >= xmin && x < xmax && y >= ymin && y < ymax; };
  std::vector<ContactView> all = w.contacts();
  const std::vector<ContactView> bonded = w.bond_contacts();
  all.insert(all.end(), bonded.begin(), bonded.end());
  for (const ContactView& c : all) {
    // Force on the second body (disc j or the disc at a wall contact) is (fx, fy); the first
    // disc feels the opposite.
    if (!c.wall && in(c.xi, c.yi)) {
      s.xx -= (c.cx - c.xi) * -c.fx;
      s.yy -= (c.cy - c.yi) * -c.fy;
      s.xy -= (c.cx - c.xi) * -c.fy;
      s.yx -= (c.cy - c.yi) * -c.fx;
    }
    const double px = c.wall ? c.xi : c.xj, py = c.wall ? c.yi : c.yj;
    if (in(px, py)) {
      s.xx -= (c.cx - px) * c.fx;
      s.yy -= (c.cy - py) * c.fy;
      s.xy -= (c.cx - px) * c.fy;
      s.yx -= (c.cy - py) * c.fx;
    }
  }
  (void)d;
  const double area = (xmax - xmin) * (ymax - ymin);
  s.xx /= area;
  s.yy /= area;
  s.xy /= area;
  s.yx /= area;
  return s;
}

}  // namespace ts::dem
