// Fixes (LAMMPS's word): things that act on a World at fixed points of every step, added and
// removed between stages. The step calls them in a fixed order:
//
//   before_step   (before integration)  1. loads and velocity drives (dem/loads.hpp)
//                                        2. servo walls (dem/servo.hpp)
//                                        3. user fixes in the order added (the DEM-FE
//                                           interface, load functions, ...)
//   after_forces  (after the force pass: positions and forces synchronous)
//                                        user fixes in the order added (measurements, monitors)
//
// A fix that holds state of its own saves it with its owner's checkpoint (the World's
// checkpoint holds servos, loads and drives; a coupled model saves its interface).
#pragma once

#include <memory>
#include <string>

namespace ts::dem {

class World;

class Fix {
 public:
  virtual ~Fix() = default;
  virtual std::string name() const = 0;
  virtual void before_step(World&) {}
  virtual void after_forces(World&) {}
};

using FixPtr = std::shared_ptr<Fix>;

}  // namespace ts::dem
