// The coupled DEM-FEM model of the TPSA test (Ngo, Indraratna & Rujikiatkamjorn 2018):
// a prepared ballast sample on an FE sub-ballast/subgrade through interface walls, lateral
// servo walls at the confining stress, a rigid plate on top loaded by a haversine stress.
//
// Stages on the shared runner (common/stage_runner.hpp), each logged and recorded in the
// results database's `stages` table:
//   preparation  the sample, prepared once by `tracksettle-offline sample` (read from its file)
//   placement    the sample's box base replaced by the FE surface (interface walls), the plate
//                placed on the ballast under it (done when the model is built)
//   settle       geostatic equilibrium of both: gravity, plate at stress_min, sides at the
//                confinement, heavy damping, until the ballast is at rest
//   cyclic       N haversine cycles; one row per cycle
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/checkpoint.hpp"
#include "coupled/interface.hpp"
#include "dem/world.hpp"
#include "fem/model.hpp"
#include "results/results_db.hpp"
#include "sim/track_config.hpp"

namespace ts::sim {

// The assembled model: what the stages step and measure.
class TpsaModel {
 public:
  // Builds from the config (the sample file, the FE mesh, interface, plate, servos). Throws
  // io::InputError naming the key for a set-up that cannot work (plate wider than the box, a
  // sample of another height, ...), before any step.
  explicit TpsaModel(const TrackConfig& c, int threads = 0);
  TpsaModel(const TpsaModel&) = delete;
  TpsaModel& operator=(const TpsaModel&) = delete;

  dem::World& world() { return *w_; }
  const dem::World& world() const { return *w_; }
  fem::Model& fe() { return *fe_; }
  const fem::Model& fe() const { return *fe_; }
  coupled::Interface& interface() { return *iface_; }

  double dt() const { return dt_; }
  double width() const { return width_; }
  double plate_width() const { return plate_width_; }
  double mass_scale() const { return mass_scale_; }  // inertial / true DEM mass (1: none)
  int fe_subcycles() const { return subcycles_; }
  std::size_t plate_wall() const { return plate_; }
  std::int64_t plate_id() const;

  // Measurements (SI). Settlements are positive downward, from the start of cycling.
  double plate_settlement() const;
  double subgrade_settlement() const;  // mean of the FE surface nodes under the plate
  double plate_stress() const;         // Pa, measured on the plate
  double box_width() const;            // m, between the side walls (they follow the confinement)
  // The smallest FE element area over its original (signed: < 0 is a folded element), and where.
  struct ElementArea {
    double ratio = 1.0, x = 0.0, y = 0.0;
  };
  ElementArea min_element_area() const;
  double plate_x0() const;             // m, the plate's left end
  double rms_speed() const;            // m/s, DEM discs
  // The coupled energy ledger (J/m): DEM and FE ledgers with the interface internal, i.e. the DEM
  // ledger's balance plus the interface walls' share of its boundary work, plus the FE ledger's
  // balance plus its external (interface) work. `input` is the work that enters the coupled
  // system: gravity on both sides, the plate and side walls, the FE's held reactions.
  struct CoupledEnergy {
    double balance = 0.0, input = 0.0;
  };
  CoupledEnergy coupled_energy() const;

  // What cycling is measured from (taken when the settling stage ends; checkpointed).
  struct Reference {
    double time = 0.0, plate_displacement = 0.0, ballast_height = 0.0;
    std::int64_t bonds_intact = 0;
    std::int64_t bonds_lost = 0;   // retired with lost discs (not breaks)
    double gravity_work = 0.0, boundary_work = 0.0;  // DEM ledger
    double interface_work = 0.0;   // the interface walls' work on the discs (DEM booking)
    double coupled_balance = 0.0;  // the coupled ledger's balance
    double box_width = 0.0;        // between the side walls
  };
  Reference ref;
  std::vector<double> surface_uy0;  // FE surface nodes' uy at the reference

  void take_reference();
  // Servo and damping settings of each stage (re-applied by a resume inside the stage).
  void settle_settings(const TrackConfig& c);
  void cyclic_settings(const TrackConfig& c);

  void save(std::ostream& o);
  void load(std::istream& in);

 private:
  std::unique_ptr<dem::World> w_;
  std::unique_ptr<fem::Model> fe_;
  std::unique_ptr<coupled::Interface> iface_;
  std::vector<int> plate_nodes_;  // FE surface nodes under the plate
  std::size_t plate_ = 0, left_ = 0, right_ = 0;
  double dt_ = 0.0, width_ = 0.0, plate_width_ = 0.0, mass_scale_ = 1.0;
  int subcycles_ = 1;
};

struct SimOptions {
  std::string out_dir;
  std::string db_path;              // default DIR/results.sqlite
  std::int64_t cycles = 0;          // > 0: overrides load.cycles
  bool progress = true;
  std::int64_t checkpoint_every_cycles = 0;  // 0: every 100 cycles
  io::CheckpointOptions checkpoint;           // stop_after counts steps
  int threads = 0;
};

struct SimSummary {
  bool finished = true;
  std::int64_t cycles_done = 0;
  double settlement_mm = 0.0, axial_strain_pct = 0.0, broken_bond_fraction = 0.0;
  double wall_s = 0.0, dt = 0.0, mass_scale = 1.0;
  int fe_subcycles = 1;
  std::string run_id, db_path;
  std::string failure;  // non-empty: the run stopped because the ballast failed (status "failed")
};

SimSummary run_sim(const TrackConfig& c, const SimOptions& o);

}  // namespace ts::sim
