// Explicit plane-strain finite elements for the subgrade (FLAC-like): 4-node quadrilaterals with
// mean-dilatation (B-bar) integration, lumped mass, Mohr-Coulomb or elastic material, local
// damping for static stages, Lysmer-Kuhlemeyer dashpots on absorbing boundaries (static
// reactions kept), node-set boundary conditions, pressure and velocity loads on edge intervals.
// Coupling API for the DEM (TPSA issue): add_force() on any node each step, positions and
// velocities out; extra nodal stiffness (wall contacts) enters the stable time step.
// Units SI, 1 m out of plane; forces are per metre of track.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "common/time_function.hpp"
#include "fem/material.hpp"

namespace ts::fem {

struct Mesh {
  std::vector<double> x, y;                 // node reference coordinates
  std::vector<std::array<int, 4>> elements;  // counter-clockwise node ids
  std::vector<int> bottom, top, left, right; // boundary node sets, ordered along the edge
  int nx = 0, ny = 0;
  double width = 0.0, height = 0.0;
};

// Structured rectangle [0, width] x [0, height]: nx x ny elements. grading < 1 makes the rows
// shrink geometrically toward the top (loaded) edge: top row height / bottom row height =
// grading. x_grading likewise makes columns shrink toward x = 0 (a symmetry plane under a load).
Mesh rectangle(double width, double height, int nx, int ny, double grading = 1.0, double x_grading = 1.0);

enum class Fix : std::uint8_t { Free = 0, X = 1, Y = 2, XY = 3 };

// Viscous: fixed while static, then Lysmer-Kuhlemeyer dashpots (normal rho Vp, shear rho Vs)
// holding the static reactions. RollerViscous: a roller (normal fixed, always) whose free
// tangential direction gets a shear dashpot rho Vs once dashpots are on: a rigid smooth side
// wall (the TPSA box) that still absorbs the shear motion along it.
enum class EdgeBc { Free, Roller, Fixed, Viscous, RollerViscous };

// A load on an interval [x0, x1] of an edge (the coordinate along it: x on the top and bottom,
// y on the left and right). Pressure (Pa, positive pushes into the body) or normal velocity
// (m/s, positive moves into the body; the tangential motion stays free, a smooth platen).
// Time function: value x factor(t).
struct Load {
  enum class Type { Pressure, Velocity } type = Type::Pressure;
  enum class Edge { Top, Bottom, Left, Right } edge = Edge::Top;
  double x0 = 0.0, x1 = 0.0, value = 0.0;
  // The factor is one of common/time_function.hpp's: the value goes from min_value (factor 0) to
  // value (factor 1); min_value is 0 unless a haversine sets it.
  enum class Time { Constant, Ramp, Haversine, Pulse, Table } time = Time::Ramp;
  double ramp_time = 0.0;                 // Ramp: linear from 0 to 1 over ramp_time
  double frequency_hz = 0.0, min_value = 0.0;  // Haversine: min + (value - min)(1 - cos 2 pi f t)/2
  double cycles = 0.0;                    // Haversine cycles (0 = forever)
  double pulse_duration = 0.0;            // Pulse: sin^2(pi t / pulse_duration) on [0, pulse_duration]
  std::vector<double> table_t, table_f;   // Table: factor history (s, -)
  std::string history_file;               // Table read from this CSV, or empty
  io::TimeFunction function() const;
  double factor(double t) const;
  double magnitude(double t) const;
};

// Energy ledger of the FE model (J per metre of thickness), accumulated since reset_energy().
// Works and dissipations are booked per step as F^n . dt v_mid, v_mid = (v^{n-1/2} + v^{n+1/2})/2,
// for which the leapfrog's kinetic energy at half steps changes by exactly the total force's
// work; the plastic work is booked independently at the Gauss points, sigma : d(eps_p), and the
// elastic strain energy is evaluated from the stresses, so balance() measures the discretisation
// (and any inconsistency) rather than closing by construction. Velocity loads are not booked.
struct EnergyLedger {
  double kinetic = 0.0;        // 1/2 m v^2 at the last half step
  double strain = 0.0;         // elastic: 1/2 sigma : C^-1 sigma over the Gauss points
  double plastic = 0.0;        // sigma : d(eps_p), accumulated
  double dashpot = 0.0;        // viscous boundaries, accumulated
  double local_damping = 0.0;  // accumulated
  double gravity_work = 0.0;   // accumulated
  double external_work = 0.0;  // pressure loads and add_force (the DEM interface), accumulated
  double reaction_work = 0.0;  // reactions held on viscous edges, accumulated
  double initial = 0.0;        // kinetic + strain at reset_energy()
  double balance() const {
    return kinetic + strain + plastic + dashpot + local_damping - gravity_work - external_work - reaction_work - initial;
  }
};

class Model {
 public:
  Model(Mesh mesh, Material material);

  // Boundary conditions on the four edges (the static stage treats Viscous as Fixed).
  void set_edges(EdgeBc left, EdgeBc right, EdgeBc bottom, EdgeBc top = EdgeBc::Free);
  void add_load(const Load& l);
  void set_gravity(double gx, double gy) { gravity_ = {gx, gy}; }
  // OpenMP threads for the internal forces of a mesh of 512 elements or more (smaller meshes sum
  // serially); 0: OpenMP's default. The sums are the same bit for bit on any count.
  void set_threads(int threads) { threads_ = threads > 0 ? threads : 0; }

  // Stable time step: safety x min over elements of (area / longest diagonal) / V_p, and over
  // nodes with extra stiffness k of 2 sqrt(m / (k_elements + k)) x safety.
  double stable_dt(double safety = 0.8) const;

  // Static stage: gravity (and loads at their t = 0 values... use for geostatic equilibrium) with
  // local damping alpha, until the unbalanced-force ratio (max nodal unbalance / mean nodal
  // gravity force, or / mean internal force when weightless) is below `ratio`; returns steps.
  // Afterwards the reactions on Viscous edges are kept and those edges become dashpots.
  std::int64_t solve_static(double alpha, double ratio, std::int64_t max_steps, double dt);
  // The static stage one step at a time (for a stage runner): step k (0-based) of the stage;
  // true when the ratio, checked every 32 steps, is below `ratio`. finish_static() ends the
  // stage as solve_static does (velocities zeroed, dashpots on).
  bool static_step(std::int64_t k, double alpha, double ratio, double dt);
  void finish_static();
  // The unbalanced-force ratio at the end of the last static stage (compare with its target).
  double static_ratio() const { return static_ratio_; }
  // Switches Viscous edges to dashpots with the current reactions held (done by solve_static;
  // call directly when there is no static stage).
  void activate_dashpots();

  // One explicit step of dt at time t (loads use t + dt/2 ... evaluated at t). local_damping:
  // FLAC local damping coefficient (0 for dynamics).
  void step(double dt, double local_damping);

  // Coupling: external forces added for the next step only (cleared after it).
  void add_force(int node, double fx, double fy) {
    fx_ext_[node] += fx;
    fy_ext_[node] += fy;
  }
  void add_stiffness(int node, double k) { k_extra_[node] += k; }  // for stable_dt
  // The energy ledger now (kinetic and strain evaluated, the rest accumulated); reset_energy()
  // zeroes the accumulators and takes the present kinetic + strain energy as the initial.
  EnergyLedger energy() const;
  void reset_energy();

  // State.
  std::size_t nodes() const { return x0_.size(); }
  std::size_t elements() const { return mesh_.elements.size(); }
  const Mesh& mesh() const { return mesh_; }
  const Material& material() const { return mat_; }
  double time() const { return time_; }
  void reset_time() { time_ = 0.0; }
  std::int64_t steps() const { return steps_; }
  const std::vector<double>& ux() const { return ux_; }
  const std::vector<double>& uy() const { return uy_; }
  const std::vector<double>& vx() const { return vx_; }
  const std::vector<double>& vy() const { return vy_; }
  double x(int n) const { return x0_[n] + ux_[n]; }
  double y(int n) const { return y0_[n] + uy_[n]; }
  std::vector<double>& ux() { return ux_; }
  std::vector<double>& uy() { return uy_; }
  std::vector<double>& vx() { return vx_; }
  std::vector<double>& vy() { return vy_; }
  // Element averages of the Gauss-point stresses (xx, yy, xy, zz) and plastic strains.
  std::array<double, 4> element_stress(std::size_t e) const;
  std::array<double, 4> element_plastic_strain(std::size_t e) const;
  double element_equivalent_plastic_strain(std::size_t e) const;
  std::vector<StressPoint>& gauss_points() { return gp_; }
  void set_initial_stress(const std::array<double, 4>& s);

  // Loads: force per metre on load k's interval (pressure: applied; velocity: reaction of the
  // soil on the prescribed nodes, positive = soil pushes back out), its mean pressure, and the
  // mean displacement of its nodes into the body (settlement, for the top edge).
  std::size_t load_count() const { return loads_.size(); }
  double load_force(std::size_t k) const;
  // Force over the loaded width: x1 - x0 for a pressure; for a velocity load the tributary width
  // of the driven nodes (load_width), which is what the nodes inside [x0, x1] carry.
  double load_pressure(std::size_t k) const { return load_force(k) / load_width_[k]; }
  double load_width(std::size_t k) const { return load_width_[k]; }
  double load_settlement(std::size_t k) const;

  // Recomputes the Gauss-point stresses from the displacements as one elastic/plastic strain
  // increment from the current stresses (for tests: a prescribed displacement field).
  void strain_from_displacement(const std::vector<double>& dux, const std::vector<double>& duy);
  const std::vector<double>& mass() const { return mass_; }
  // Soil (internal) force on each node from the current stresses; a fixed node's reaction is
  // minus (soil + gravity + external).
  const std::vector<double>& soil_fx() const { return fx_; }
  const std::vector<double>& soil_fy() const { return fy_; }
  const std::array<double, 2>& gravity() const { return gravity_; }
  void set_fix(int n, Fix f) { fix_[n] = static_cast<std::uint8_t>(f); }

  // Checkpoint: the whole evolving state (displacements, velocities, stresses and plastic
  // strains, dashpots and held reactions, constraints, time, steps), binary. load() needs a
  // model built from the same mesh, material, edges and loads; throws std::runtime_error when
  // the stream does not fit it.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  void build();
  template <class Self, class IO>
  static void state_io(Self& m, IO& io);  // the checkpointed members, one list for save and load
  void compute_internal(const std::vector<double>& dux, const std::vector<double>& duy, bool update);
  void element_internal(std::size_t e, const std::vector<double>& dux, const std::vector<double>& duy, bool update);
  void apply_edges(bool static_stage);
  Mesh mesh_;
  Material mat_;
  Constants k_;
  std::vector<double> x0_, y0_, ux_, uy_, vx_, vy_, mass_, fx_, fy_, fx_ext_, fy_ext_, k_extra_, k_node_;
  std::vector<double> px_, py_;  // pressure loads of the last step (kept for the static check)
  std::vector<double> cx_, cy_, rx_, ry_;  // dashpot coefficients, held reactions
  std::vector<std::uint8_t> fix_;
  // Per element: shape-function derivatives at the 4 Gauss points (b-bar folded in) and weights.
  struct ElemGeom {
    std::array<std::array<double, 4>, 4> bx, by;  // [gauss][node]
    std::array<double, 4> w;                      // det J x weight
    std::array<double, 4> bbx, bby;               // element means of bx, by (mean dilatation)
    double area;
    double length;                                // area / longest diagonal (stable step)
  };
  std::vector<ElemGeom> geom_;
  // Elements grouped so that no two of a group share a node: each group's force scatter runs
  // in parallel without races, and every node sums its contributions in the same order
  // whatever the thread count (results do not depend on it).
  std::vector<std::vector<std::uint32_t>> colours_;
  std::vector<StressPoint> gp_;
  std::vector<Load> loads_;
  std::vector<std::vector<int>> load_nodes_;       // nodes of each load's interval
  std::vector<std::vector<double>> load_share_;    // consistent nodal share of a unit pressure
  std::vector<std::array<double, 2>> load_normal_;  // inward unit normal of each load's edge
  std::vector<double> load_width_;                  // m: the width each load's pressure is over
  std::array<EdgeBc, 4> edge_{EdgeBc::Free, EdgeBc::Free, EdgeBc::Free, EdgeBc::Free};
  std::array<double, 2> gravity_{0.0, 0.0};
  bool dashpots_ = false;
  double static_ratio_ = 0.0;
  double time_ = 0.0;
  std::int64_t steps_ = 0;
  int threads_ = 0;  // set_threads
  std::vector<double> dux_, duy_;
  EnergyLedger ledger_;             // accumulated terms (kinetic, strain: evaluated in energy())
  std::vector<double> plastic_work_;  // per element, accumulated (no race in the colour loop)
  std::vector<double> reaction_;  // per load (velocity): vertical reaction force
};

}  // namespace ts::fem
