// Loads a scene prescribes on bodies, evaluated before every step at the step's time (LAMMPS
// `fix addforce` / `fix move`-like):
//   BodyLoad       an external force and moment on a disc or a clump, amplitude x f(t);
//   VelocityDrive  the velocity of chosen degrees of freedom (x, y, rotation) of a disc,
//                  amplitude x f(t); the other degrees of freedom stay free.
// f is a common/time_function.hpp function. A drive sets the half-step velocity that moves
// the disc from t to t + dt to its value at t + dt/2 (the midpoint rule: exact displacement
// for a linear history, second order otherwise). Work done by loads and by the reactions on
// driven degrees of freedom is booked as boundary work in the energy ledger.
#pragma once

#include <cstdint>

#include "common/time_function.hpp"

namespace ts::dem {

class World;

struct BodyLoad {
  std::int32_t disc_tag = -1;   // creation tag of the disc, or -1
  std::int32_t clump = -1;      // clump index, or -1
  double fx = 0.0, fy = 0.0, moment = 0.0;  // N/m, N/m, N m/m (per metre of thickness)
  io::TimeFunction history;
};

struct VelocityDrive {
  enum : std::uint8_t { X = 1, Y = 2, Rotation = 4 };
  std::int32_t disc_tag = -1;
  std::uint8_t dofs = 0;        // which of X, Y, Rotation are prescribed
  double vx = 0.0, vy = 0.0, omega = 0.0;  // m/s, m/s, rad/s
  io::TimeFunction history;
};

// Marks the driven degrees of freedom (World::initialize calls it; throws
// std::invalid_argument naming a disc that cannot be driven: a clump member).
void setup_drives(World& w);
// Sets the external loads and driven velocities for the step from t = w.time().
void apply_loads(World& w);

}  // namespace ts::dem
