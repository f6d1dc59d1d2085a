// Boundary controllers acting on walls.
//
// Stress servo (PFC practice, numerics.md section 3.5): the wall moves along `direction` (unit
// vector pointing into the sample) with v = G (sigma_target - sigma_measured), where
// sigma_measured is the discs' push on the wall per unit length (compression positive) and
// G = gain * L / (k_n N_c dt), which bounds each step's stress change to `gain` of the error.
// |v| <= max_speed. The target is constant or a haversine
// sigma(t) = sigma_min + (sigma_max - sigma_min) (1 - cos 2 pi f t) / 2 (cyclic plate load; the
// library's io::TimeFunction, optionally for a number of cycles).
//
// Force-driven plate: the wall is a rigid plate of `mass` (kg per metre) moving along
// `direction` under a prescribed force history F(t) (N/m, piecewise linear) minus the discs'
// push: m a = F(t) - F_discs. This keeps the plate's inertia, as the dynamic actuator has.
// ForceHaversine is the same plate under the haversine stress of the Haversine mode times the
// loaded length, F(t) = sigma(t) L: a cyclic load applied as a force, not followed by a servo.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dem/vec2.hpp"

namespace ts::dem {

class World;

struct Servo {
  enum class Mode { Stress, Haversine, Force, ForceHaversine };
  // The wall, by its id (World::walls[k].id): an index would attach the servo to another wall
  // once walls are added or replaced (an FE interface). Resolved to wall_index at set-up.
  std::int64_t wall_id = -1;
  Mode mode = Mode::Stress;
  Vec2 direction{0.0, -1.0};      // unit vector into the sample
  double stress = 0.0;            // Pa, constant target (Stress)
  double stress_min = 0.0, stress_max = 0.0, frequency = 0.0;  // Haversine, ForceHaversine
  double cycles = 0.0;            // Haversine cycles (0 = forever; after them the target is stress_min)
  double t0 = 0.0;                // s: time origin of the target history (a stage that starts it mid-run)
  double gain = 0.5;
  double max_speed = 1.0;         // m/s
  double mass = 0.0;              // kg/m (Force, ForceHaversine)
  // A slow confining system (Stress, Haversine): one that holds a mean pressure and does not
  // follow each load pulse, as a laboratory's hydraulic confinement. With slow_speed > 0 the
  // wall acts on the measured stress averaged over average_time (an exponential filter, time
  // constant average_time: over one load cycle it passes ~16 % of a haversine's swing):
  // v = min(slow_speed, max_speed) clamp((target - mean) / (0.1 target), -1, 1), full speed when the mean is off
  // by 10 % or more. (A gain on the contact stiffness, as the per-step servo has, would be far
  // too slow here: a packing is much softer than its wall contacts, and a per-step servo only
  // works because it corrects every step.) 0: the per-step servo (PFC practice).
  double slow_speed = 0.0;    // m/s
  double average_time = 0.0;  // s
  std::vector<double> history_t, history_f;  // s, N/m (Force)
  // Loaded length for the stress: the wall's length, or, when set, the current distance
  // between two other walls, by id (e.g. the side walls of a box whose top is servo-controlled).
  std::int64_t span_a_id = -1, span_b_id = -1;
  // Indices of those walls, derived by World's set-up (initialize, reconfigure).
  std::size_t wall_index = 0;
  std::int64_t span_a = -1, span_b = -1;
  // State and outputs.
  double velocity = 0.0;          // along direction (m/s)
  double displacement = 0.0;      // along direction since t = 0 (m)
  double measured = 0.0;          // Pa
  double measured_mean = 0.0;     // Pa, the averaged stress a slow servo acts on
  double target = 0.0;            // Pa (Force: applied force per length / length; ForceHaversine: sigma(t))

  double target_at(double t) const;
};

// Measures every servo's wall stress from the last force evaluation and sets the wall's
// end-point velocities for the next step. The World's second built-in fix (dem/fix.hpp).
void update_servos(World& w, std::vector<Servo>& servos);
// Resolves the servos' wall ids to indices; throws std::invalid_argument for an unknown id.
void resolve_servo_walls(World& w);

// Average stress tensor (Love-Weber) of the discs whose centres lie in a rectangle:
// sigma_ij = -(1/A) sum_p sum_c (x_c - x_p)_i F_j, with F the contact force on disc p at
// contact point x_c and A the rectangle's area (per unit thickness). Compression positive.
struct Stress2 {
  double xx = 0.0, yy = 0.0, xy = 0.0, yx = 0.0;
};
Stress2 love_weber(const World& w, double xmin, double xmax, double ymin, double ymax);

}  // namespace ts::dem
