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
  // Grain (solid) density, kg/m^3: 2650, typical of the latite/basalt ballast of NSW. Each
  // grain's discs carry the mass of its outline. 0 = "2d_equivalent": unit_weight /
  // (g (1 - porosity_2d)), for packings that cannot reach the target with the real density.
  double grain_density = 2650.0;
  double porosity_2d = 0.40;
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
};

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
  double disc_coverage = 0.0;         // disc area / outline area over all grains
  std::size_t discs = 0, bonds = 0, bonds_broken = 0;
  std::int64_t steps = 0;
  double dt = 0.0;
};

// Throws std::invalid_argument naming the setting for an unusable configuration.
void validate(const SampleConfig& c);

// Builds the sample into `world` (which must be empty); `log` receives progress lines.
SampleReport prepare_sample(const SampleConfig& c, dem::World& world,
                            const std::function<void(const std::string&)>& log = {});

// Writes sample.toml (a scene for `tracksettle-offline dem`), grains.csv, psd.csv,
// layers.csv and sample.json into dir.
void write_sample(const std::string& dir, const SampleConfig& c, const dem::World& world,
                  const SampleReport& r);

}  // namespace ts::track
