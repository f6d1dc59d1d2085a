// TRACK.toml: the coupled DEM-FEM model of the TPSA test (`tracksettle-offline sim`). Defaults
// reproduce Ngo, Indraratna & Rujikiatkamjorn (2018) §2-4; every value is a key (README.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fem/material.hpp"

namespace ts::sim {

struct TrackConfig {
  std::string file;           // the config, for messages
  // The ballast: a prepared sample (`tracksettle-offline sample`'s DIR/sample.toml), path
  // relative to the config file. Its box width is the model's width.
  std::string sample;
  double ballast_height = 0.3;  // m: the sample's nominal height (checked against its surface)

  // Sub-ballast/subgrade (FE, plane strain): depth, mesh, Mohr-Coulomb soil (seed paper §3).
  double subgrade_depth = 0.15;
  int nx = 0;                 // 0: about 25 mm elements across the width
  int ny = 6;
  fem::Material soil;         // E 45 MPa, nu 0.32, c 17 kPa, phi 14, psi 4, 18.5 kN/m^3
  // The ballast-subgrade interface walls (one per FE top edge): contact stiffness, friction.
  double interface_kn = 0.0, interface_ks = 0.0;  // 0: the grains' kn, ks (as the plate's)
  double interface_friction = 0.8;

  // Loading (seed paper §2): a rigid plate (sleeper) centred on top, a haversine stress.
  double plate_width = 0.0;   // m; 0: the box width less 10 mm each side
  double stress_max = 420e3;  // Pa
  double stress_min = 10e3;   // Pa: the plate stays seated (README: why)
  double frequency = 15.0;    // Hz
  std::int64_t cycles = 10000;
  double confinement = 10e3;  // Pa, lateral servo walls on the ballast
  // The side walls while cycling (README: why it decides the response): "servo" holds the
  // confinement (the paper's statement); "held" fixes them where the confinement left them at
  // the end of settling (a rigid box: the lateral stress then follows the load).
  std::string sides = "servo";
  // The load actuator: "servo" (the plate a stress servo following the haversine, the default)
  // or "force" (a rigid plate of plate_mass under the haversine stress times its width, m a =
  // F(t) - the discs' push: the dynamic actuator; dem::Servo::Mode::ForceHaversine).
  std::string actuator = "servo";
  double plate_mass = 100.0;  // kg per metre of thickness (actuator = "force"); assumed, not in the paper
  // m/s, "servo" only: the side walls hold the confinement averaged over a load cycle, moving at
  // most this fast (a slow confining system); 0: they answer every step.
  double confinement_speed = 0.0;
  // The run stops, status "failed", when the ballast has failed: the box between the side walls
  // wider than its start by this fraction (the ballast spreads off the subgrade), or the axial
  // strain above this.
  double failure_spread = 0.05, failure_strain = 0.25;
  // ... or when an FE element's area has fallen below this fraction of its original: the soil has
  // flowed (a small-strain mesh folds over; the Mohr-Coulomb subgrade under a load past its
  // strength, docs/tpsa.md).
  double failure_element_area = 0.2;

  // Numerics (README: the tractability decisions; all printed at start, stored in the results).
  // sets dt = 1 / (f steps_per_cycle); 4,000: within 1 +- 6 % of unscaled at N = 100 (docs/tpsa.md)
  std::int64_t steps_per_cycle = 4000;
  bool mass_scaling = true;   // raise DEM inertial masses when dt exceeds the DEM's stable step
  bool mass_scaling_fixed = false;  // derive them once (dem::SolverSettings::mass_scaling_fixed)
  double dt_safety = 0.8;     // scaled masses make dt this fraction of each disc's sqrt(m/k)
  double local_damping = 0.1; // DEM local damping while cycling (0.7 = PFC default, very heavy)
  double fe_damping = 0.0;    // FE local damping while cycling (0: dynamic, dashpots absorb)
  int fe_subcycles = 0;       // 0: as many as the FE stable step needs
  double settle_damping = 0.7;      // both sides, while the ballast settles onto the subgrade
  double settle_speed = 0.002;      // m/s rms disc speed that ends the settling stage
  double settle_ratio = 1e-3;       // FE unbalanced-force ratio that ends it too
  std::int64_t settle_max_steps = 200000;
  double skin = 0.0;  // m, the DEM neighbour-list skin; 0: automatic (0.25 x the smallest radius)
  // Skins a fast disc's own extra reach may reach (dem::SolverSettings::adaptive_skin; 0: off):
  // the reference's 100 cycles 1.11x faster, 15,510 rebuilds down to 7,180 (docs/tpsa.md Speed).
  double adaptive_skin = 16.0;
  double servo_gain = 1.0;  // the plate lags the haversine less (README: measured)
  int threads = 0;

  // Outputs.
  std::vector<std::int64_t> snapshots = {10, 100, 500, 1000, 2000, 5000, 10000};
  std::vector<std::int64_t> hysteresis = {1, 10, 100, 1000, 5000, 10000};
  int hysteresis_samples = 64;       // per recorded cycle
  bool vtk = true;
  std::string run_id;                // default: the output directory's name
  // Provenance a campaign writes into each case (runs.campaign, runs.sample_seed).
  std::string campaign;
  std::int64_t sample_seed = 0;
};

// Throws io::InputError "FILE: key = value: problem" (exit 2).
TrackConfig load_track_config(const std::string& file);

}  // namespace ts::sim
