// DEM-FE interface (shared/reference/research/numerics.md section 6, Itasca "wall-zone" logic):
// one DEM wall per FE boundary edge, its end points slaved to the edge's two nodes; the force
// the discs exert on each wall, split onto its end points by the linear edge shape functions
// (World computes force_p1/force_p2), goes to those nodes. Resultant, moment and power pass
// exactly. One time step for both sides; the FE sees the DEM forces of the previous pass (the
// one-step lag of Itasca's coupled codes).
//
// Per step: FE nodes get the wall forces and step; each wall is then set to its nodes'
// positions before that step with their new velocities, so the DEM step, which advances walls
// by v dt, puts them exactly on the FE nodes' new positions, and computes the next forces there.
// That first half is a fix (dem/fix.hpp) at the DEM step's before_step hook, after the loads
// and servos: every world.step() is a coupled step once the interface exists.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "dem/world.hpp"
#include "fem/model.hpp"

namespace ts::coupled {

class Interface {
 public:
  // Adds one wall per segment of the FE top edge to `world` (call before world.initialize()),
  // with the given contact stiffness and friction.
  Interface(dem::World& world, fem::Model& fe, double kn, double ks, double friction);
  ~Interface();
  Interface(const Interface&) = delete;
  Interface& operator=(const Interface&) = delete;

  // One coupled step of dt, the common step: set world.settings.dt = dt, at most the FE's
  // stable_dt() (which includes the wall stiffness added here) and the DEM's stable step.
  // FE local damping fe_damping.
  void step(double dt, double fe_damping);
  // The common step and FE damping that world.step() uses (step() sets them).
  void set_step(double dt, double fe_damping) {
    dt_ = dt;
    fe_damping_ = fe_damping;
  }
  // The coupling half of a step (the fix's before_step): forces to the nodes, FE step, walls
  // onto the nodes. Throws std::logic_error when the DEM step differs from the coupled one.
  void before_dem_step();

  // Checks, for the forces handed over at the last step: their sum over the nodes, and the
  // discs' total force on the walls they came from (equal to round-off).
  double node_force_y() const { return fy_; }
  double wall_force_y() const { return wall_fy_; }
  const std::vector<std::size_t>& walls() const { return walls_; }
  const std::vector<int>& nodes() const { return nodes_; }

 private:
  dem::World& w_;
  fem::Model& m_;
  std::vector<int> nodes_;           // FE top-edge nodes, in order
  std::vector<std::size_t> walls_;   // DEM wall k spans nodes_[k], nodes_[k + 1]
  std::vector<std::int64_t> wall_ids_;  // their ids: the indices are checked against them
  double dt_ = 0.0, fe_damping_ = 0.0;
  std::string fix_name_;
  std::vector<double> x_old_, y_old_;
  double fy_ = 0.0, wall_fy_ = 0.0;
};

}  // namespace ts::coupled
