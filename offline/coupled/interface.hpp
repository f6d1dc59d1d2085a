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
  // FE subcycling: n FE steps of dt / n per DEM step, each with the DEM forces of the last pass
  // (constant over the DEM step, so the impulse passes exactly); the walls then move with the
  // nodes' mean velocity over the DEM step, (x_new - x_old) / dt, and land on the nodes. For an FE
  // model whose stable step is below the (mass-scaled) DEM step.
  void set_subcycles(int n);
  int subcycles() const { return subcycles_; }
  // The coupling half of a step (the fix's before_step): forces to the nodes, FE step, walls
  // onto the nodes. Throws std::logic_error when the DEM step differs from the coupled one.
  void before_dem_step();

  // Checks, for the forces handed over at the last step: their sum over the nodes, and the
  // discs' total force on the walls they came from (equal to round-off).
  double node_force_y() const { return fy_; }
  double wall_force_y() const { return wall_fy_; }
  const std::vector<std::size_t>& walls() const { return walls_; }
  // Power audit (numerics.md 6 (b)), accumulated over the run: the work of the handed-over forces
  // along the walls' end-point displacements, and the work the FE nodes receive from them
  // (summed over FE substeps). Equal to round-off when the transfer is consistent.
  double work_walls() const { return work_walls_; }
  double work_nodes() const { return work_nodes_; }
  // The work the interface walls did on the discs as the DEM's ledger books it (Wall::work, the
  // trapezoidal rule over each step's move): its part of EnergyLedger::boundary_work, so a coupled
  // ledger can treat the interface as internal (coupled::Interface + DEM + FE ledgers). Booked
  // only while the world tracks energy (dem::SolverSettings::track_energy). run.json's
  // work_walls/work_nodes are the transfer audit (force of the pass before each move along it)
  // and differ from this by a term of order dt.
  double work_on_discs() const;
  // Wall time spent in the coupling half of the steps (FE steps included), for profiles.
  double seconds() const { return seconds_; }
  // The interface's state for a checkpoint (the audit sums), written and read in this order.
  template <class IO>
  void state_io(IO& io) {
    io.pod(work_walls_);
    io.pod(work_nodes_);
    io.pod(fy_);
    io.pod(wall_fy_);
  }
  const std::vector<int>& nodes() const { return nodes_; }

 private:
  dem::World& w_;
  fem::Model& m_;
  std::vector<int> nodes_;           // FE top-edge nodes, in order
  std::vector<std::size_t> walls_;   // DEM wall k spans nodes_[k], nodes_[k + 1]
  std::vector<std::int64_t> wall_ids_;  // their ids: the indices are checked against them
  double dt_ = 0.0, fe_damping_ = 0.0;
  int subcycles_ = 1;
  std::string fix_name_;
  std::vector<double> x_old_, y_old_;
  double fy_ = 0.0, wall_fy_ = 0.0;
  // Throws std::logic_error when an interface wall is not where its id was (walls are by id).
  void check_walls() const;
  double work_walls_ = 0.0, work_nodes_ = 0.0;
  double seconds_ = 0.0;  // not checkpointed: the time of this process
  std::vector<double> fx_node_, fy_node_;  // forces handed to each top node this step
  std::vector<double> sub_x_, sub_y_;      // node positions at the start of an FE substep
};

}  // namespace ts::coupled
