// Ballast sample preparation as in the TPSA lab (Ngo et al. 2018 §2): grains are rained into
// a box layer by layer, each 50 mm lift is compacted by a plate to the target bulk unit weight,
// and the achieved unit weight and porosity are measured at the end by lowering a probe plate
// onto the surface. The result is a DEM scene (sample.toml) that `tracksettle-offline dem`
// runs, and that the TPSA model starts from.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/checkpoint.hpp"

#include "dem/world.hpp"
#include "track/grains.hpp"

namespace ts::track {

enum class GrainKind { Bonded, Clumped };

struct SampleConfig {
  // Box (m): inner width and the height of the compacted sample, in lifts of `layer`.
  double width = 0.8;   // TPSA length 800 mm (plane-strain section)
  double height = 0.3;  // 300 mm of ballast
  double layer = 0.05;  // 50 mm lifts
  // Bulk unit weight (N/m^3) of the compacted sample, the seed paper's 15.3 kN/m^3 (its Table 1
  // lists it as "particle unit weight"; numerics.md reads it as the bulk value, as here).
  double unit_weight = 15.3e3;
  // Grain (solid) density, kg/m^3; each grain's discs carry the mass of its outline.
  // 0 = "2d_equivalent" (default): unit_weight / (g (1 - porosity_2d)). A 2D packing of these
  // grains compacts to a porosity of about 0.19-0.20 (measured over the mean surface, issue 16),
  // not the 0.41 of 3D ballast, so with the real 2650 kg/m^3 (latite) a level sample weighs
  // ~21 kN/m^3; the 2D-equivalent density (1950 kg/m^3) gives the paper's bulk 15.3 kN/m^3.
  double grain_density = 0.0;
  double porosity_2d = 0.12;
  double gravity = 9.81;
  std::uint64_t seed = 1;
  GrainKind kind = GrainKind::Bonded;
  std::vector<std::size_t> templates;  // empty = the whole library
  SieveTable psd = default_ballast_gradation();
  FillSettings fill;

  // Materials (seed paper Table 1). stiffness_mode "ball": kn, ks are ball properties.
  dem::StiffnessMode stiffness_mode = dem::StiffnessMode::Ball;
  double kn = 3.58e8, ks = 3.58e8, friction = 0.8;
  double wall_kn = 3e7, wall_ks = 3e7, wall_friction = 0.0;  // smooth box, as the TPSA's
  double bond_kn = 6.25e10, bond_ks = 6.25e10;  // N/m^3
  bool bond_stiffness_per_bond = false;         // true: N/m per bond (the other reading)
  double bond_tensile = 5.78e6, bond_shear = 5.78e6, bond_radius_multiplier = 0.5;

  // Preparation (quasi-static; these damp the deposition, they are not physical).
  double local_damping = 0.5;
  // Grain friction while raining and compacting (PFC practice: a low friction lets the plate
  // reach a dense state, as the lab's vibrating compaction does); the material friction is
  // restored for the final settling and in the written scene.
  double preparation_friction = 0.2;
  // Friction while the grains rain in: higher than the compaction friction so that a lift lands
  // looser than the target and the plate, not the fall, sets its density.
  double deposition_friction = 0.5;
  double compaction_speed = 0.02;          // m/s, plate speed
  double max_compaction_stress = 100e3;    // Pa: the plate stops if the lift resists more
  int compaction_cycles = 6;               // presses per lift when the plate stalls (vibration)
  double probe_stress = 1e3;               // Pa: the final plate rests on the surface at this
  double settle_speed = 0.01;              // m/s: settled when the discs' rms speed is lower
  double settle_min_time = 0.03, settle_max_time = 1.0;  // s per stage
  int threads = 0;
  // s: the preparation's step with density scaling of the small discs (0: no scaling, the
  // automatic step). The preparation is quasi-static; the written scene has the true masses.
  double mass_scaling_dt = 1.5e-5;

  // What makes a sample "prepared" (issue 16): the surface range (highest minus lowest column
  // top, columns of about one d50, those within one d50 of a side wall left out) at most
  // surface_range_d50 x d50, and the unit weight over the mean surface height within
  // unit_weight_tolerance of the target.
  double surface_range_d50 = 1.0;
  double unit_weight_tolerance = 0.05;
};

// The top of the sample in columns of about one d50 across the box: per column the top of the
// highest disc whose centre lies in it.
struct SurfaceProfile {
  double column = 0.0;                 // m, column width (width / round(width / d50))
  std::vector<double> top;             // m, per column, left to right
  double min = 0.0, mean = 0.0, max = 0.0;  // m, over all columns
  double inner_min = 0.0, inner_max = 0.0;  // m, over the columns at least one d50 from the walls
  double inner_range() const { return inner_max - inner_min; }
};
SurfaceProfile surface_profile(const dem::World& w, double width, double d50);

struct LayerReport {
  int layer = 0;
  int grains = 0;
  int discs = 0;
  double target_top = 0.0;       // m: plate height that gives the target unit weight
  double compacted_top = 0.0;    // m: where the plate stopped
  double plate_stress_max = 0.0; // Pa
  int presses = 0;               // compaction cycles used
  bool reached = false;          // the plate reached target_top below max_compaction_stress
  bool settled = false;          // deposition and release both settled before settle_max_time
  double unit_weight = 0.0;      // N/m^3 of the lifts so far at the compacted height
  std::int64_t steps = 0;
  // Measured after the lift was released and settled (issue 16).
  double surface_min = 0.0, surface_mean = 0.0, surface_max = 0.0;  // m, column tops
  double unit_weight_mean_surface = 0.0;  // N/m^3: g M / (width x mean surface height)
  int plate_grains = 0;          // grains touching the plate at the end of the press
  int stalled_presses = 0;       // presses that stopped above target_top at max_compaction_stress
};

struct SampleReport {
  std::vector<LayerReport> layers;
  std::vector<GrainSpec> grains;
  std::vector<FilledGrain> filled;
  std::vector<Vec2> grain_position;   // placement (centroid) of each grain
  double grain_density = 0.0;
  double total_mass = 0.0;            // kg per metre
  double d50_target = 0.0, d50_sample = 0.0;  // m
  double surface_height = 0.0;        // m, probe plate height at probe_stress
  double unit_weight = 0.0;           // N/m^3 = g M / (width * surface_height)
  double porosity = 0.0;              // 1 - unit_weight / (rho_s g), outline areas
  // Over the mean surface height (the column tops' mean): what a person measuring the layer
  // gets; and over the central half of the box (x in [W/4, 3W/4], grains by disc centres).
  SurfaceProfile surface;
  double unit_weight_mean_surface = 0.0, porosity_mean_surface = 0.0;
  double unit_weight_central = 0.0, porosity_central = 0.0;
  int probe_plate_grains = 0;         // grains touching the probe plate
  int plate_grains = 0;               // grains touching the plate at the end of the last press
  bool prepared = false;              // surface range and unit weight within the limits
  std::string not_prepared;           // why not, when not
  double wall_seconds = 0.0;          // of the stepping in this run (timing: not reproducible)
  double disc_coverage = 0.0;         // disc area / outline area over all grains
  std::size_t discs = 0, bonds = 0, bonds_broken = 0;
  std::int64_t steps = 0;
  double dt = 0.0;
};

// Throws std::invalid_argument naming the setting for an unusable configuration.
void validate(const SampleConfig& c);

struct PrepareOptions {
  // Checkpointing (stage runner, common/stage_runner.hpp): DIR/checkpoint.bin; empty dir: none.
  std::string dir;
  io::CheckpointOptions checkpoint;
  bool progress = false;  // the runner's progress line on stderr
};

// Builds the sample into `world` (which must be empty); `log` receives progress lines.
// The preparation runs as stages of the stage runner: with PrepareOptions::dir it checkpoints
// and resumes (the world is rebuilt up to the lift the checkpoint was in, then loaded).
// `finished` (when given) says whether it ran to the end; a run stopped early returns a
// partial report.
SampleReport prepare_sample(const SampleConfig& c, dem::World& world,
                            const std::function<void(const std::string&)>& log = {},
                            const PrepareOptions& options = {}, bool* finished = nullptr);

// Writes sample.toml (a scene for `tracksettle-offline dem`), grains.csv, psd.csv,
// layers.csv and sample.json into dir.
void write_sample(const std::string& dir, const SampleConfig& c, const dem::World& world,
                  const SampleReport& r);

}  // namespace ts::track
