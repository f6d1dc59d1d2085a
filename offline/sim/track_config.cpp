#include "sim/track_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#include "common/input.hpp"

namespace ts::sim {

TrackConfig load_track_config(const std::string& file) {
  const toml::table root_table = io::parse_toml_file(file);
  io::Table top(root_table, "", file);
  TrackConfig c;
  c.file = file;
  c.soil.model = fem::Material::Model::MohrCoulomb;
  c.soil.density = 18.5e3 / 9.81;  // 18.5 kN/m^3 (seed paper §2)
  const std::filesystem::path base = std::filesystem::path(file).parent_path();
  auto relative = [&](const std::string& p) { return std::filesystem::path(p).is_absolute() || base.empty() ? p : (base / p).string(); };
  if (!top.has("sample")) top.fail("sample", "missing: the prepared ballast sample (DIR/sample.toml of tracksettle-offline sample)");
  c.sample = relative(top.string("sample"));
  if (!std::filesystem::exists(c.sample)) top.fail("sample", "no such file: " + c.sample);
  c.run_id = top.string_or("run_id", "");
  c.campaign = top.string_or("campaign", "");
  c.sample_seed = top.integer_or("sample_seed", 0);
  if (c.sample_seed < 0) top.fail("sample_seed", "must be >= 0 (the prepared sample's seed, provenance only)");
  if (auto t = top.table("ballast")) {
    c.ballast_height = t->number_or("height", c.ballast_height);
    if (!(c.ballast_height > 0.0)) t->fail("height", "must be > 0 (m)");
    t->finish();
  }
  if (auto t = top.table("subgrade")) {
    c.subgrade_depth = t->number_or("depth", c.subgrade_depth);
    c.nx = static_cast<int>(t->integer_or("nx", c.nx));
    c.ny = static_cast<int>(t->integer_or("ny", c.ny));
    c.soil.E = t->number_or("E", c.soil.E);
    c.soil.nu = t->number_or("nu", c.soil.nu);
    c.soil.cohesion = t->number_or("cohesion", c.soil.cohesion);
    c.soil.friction_deg = t->number_or("friction_deg", c.soil.friction_deg);
    c.soil.dilation_deg = t->number_or("dilation_deg", c.soil.dilation_deg);
    if (t->has("unit_weight")) c.soil.density = t->number("unit_weight") / 9.81;
    const std::string model = t->string_or("model", "mohr_coulomb");
    if (model == "elastic") c.soil.model = fem::Material::Model::Elastic;
    else if (model != "mohr_coulomb") t->fail("model", "must be \"mohr_coulomb\" or \"elastic\"");
    c.interface_kn = t->number_or("interface_kn", c.interface_kn);
    c.interface_ks = t->number_or("interface_ks", c.interface_ks);
    c.interface_friction = t->number_or("interface_friction", c.interface_friction);
    if (!(c.subgrade_depth > 0.0)) t->fail("depth", "must be > 0 (m)");
    if (c.nx < 0 || c.nx > 2000) t->fail("nx", "must be in [1, 2000] (0: automatic)");
    if (c.ny < 1 || c.ny > 500) t->fail("ny", "must be in [1, 500]");
    if (!(c.soil.E > 0.0)) t->fail("E", "must be > 0 (Pa)");
    if (!(c.soil.nu > -1.0 && c.soil.nu < 0.5)) t->fail("nu", "must be in (-1, 0.5)");
    if (!(c.soil.cohesion >= 0.0)) t->fail("cohesion", "must be >= 0 (Pa)");
    if (!(c.soil.friction_deg >= 0.0 && c.soil.friction_deg < 90.0)) t->fail("friction_deg", "must be in [0, 90)");
    if (!(c.soil.dilation_deg >= 0.0 && c.soil.dilation_deg <= c.soil.friction_deg)) t->fail("dilation_deg", "must be in [0, friction_deg]");
    if (!(c.soil.density > 0.0)) t->fail("unit_weight", "must be > 0 (N/m^3)");
    if (!(c.interface_kn >= 0.0 && c.interface_ks >= 0.0)) t->fail("interface_kn", "must be >= 0 (0: the grains' stiffness)");
    if (!(c.interface_friction >= 0.0)) t->fail("interface_friction", "must be >= 0");
    t->finish();
  }
  if (auto t = top.table("load")) {
    c.plate_width = t->number_or("plate_width", c.plate_width);
    c.stress_max = t->number_or("stress_max", c.stress_max);
    c.stress_min = t->number_or("stress_min", c.stress_min);
    c.frequency = t->number_or("frequency", c.frequency);
    c.cycles = t->integer_or("cycles", c.cycles);
    c.confinement = t->number_or("confinement", c.confinement);
    c.confinement_speed = t->number_or("confinement_speed", c.confinement_speed);
    c.sides = t->string_or("sides", c.sides);
    c.actuator = t->string_or("actuator", c.actuator);
    c.plate_mass = t->number_or("plate_mass", c.plate_mass);
    if (c.actuator != "servo" && c.actuator != "force") t->fail("actuator", "\"" + c.actuator + "\": expected \"servo\" or \"force\"");
    if (!(c.plate_mass > 0.0 && c.plate_mass < 1e7)) t->fail("plate_mass", "must be in (0, 1e7) kg per metre of thickness");
    c.failure_spread = t->number_or("failure_spread", c.failure_spread);
    c.failure_strain = t->number_or("failure_strain", c.failure_strain);
    c.failure_element_area = t->number_or("failure_element_area", c.failure_element_area);
    if (!(c.failure_element_area >= 0.0 && c.failure_element_area < 1.0))
      t->fail("failure_element_area", "must be in [0, 1) (a fraction of an element's original area; 0: never)");
    if (c.sides != "servo" && c.sides != "held") t->fail("sides", "\"" + c.sides + "\": expected \"servo\" or \"held\"");
    if (c.sides == "held" && c.confinement_speed > 0.0)
      t->fail("confinement_speed", "applies to sides = \"servo\" only (held walls do not move)");
    if (!(c.failure_spread > 0.0 && c.failure_spread <= 1.0)) t->fail("failure_spread", "must be in (0, 1] (a fraction of the box width)");
    if (!(c.failure_strain > 0.0 && c.failure_strain <= 1.0)) t->fail("failure_strain", "must be in (0, 1] (a strain, not per cent)");
    if (!(c.plate_width >= 0.0)) t->fail("plate_width", "must be > 0 (m; 0: the box width less 10 mm each side)");
    if (!(c.stress_min >= 0.0)) t->fail("stress_min", "must be >= 0 (Pa)");
    if (!(c.stress_max > c.stress_min)) t->fail("stress_max", "must exceed stress_min (Pa)");
    if (!(c.frequency > 0.0 && c.frequency <= 200.0)) t->fail("frequency", "must be in (0, 200] Hz");
    if (c.cycles < 1) t->fail("cycles", "must be >= 1");
    if (!(c.confinement > 0.0)) t->fail("confinement", "must be > 0 (Pa)");
    if (!(c.confinement_speed >= 0.0 && c.confinement_speed <= 1.0))
      t->fail("confinement_speed", "must be in [0, 1] m/s (0: the side walls answer every step)");
    t->finish();
  }
  if (auto t = top.table("numerics")) {
    c.steps_per_cycle = t->integer_or("steps_per_cycle", c.steps_per_cycle);
    c.mass_scaling = t->boolean_or("mass_scaling", c.mass_scaling);
    c.mass_scaling_fixed = t->boolean_or("mass_scaling_fixed", c.mass_scaling_fixed);
    c.dt_safety = t->number_or("dt_safety", c.dt_safety);
    if (!(c.dt_safety > 0.0 && c.dt_safety <= 1.0)) t->fail("dt_safety", "must be in (0, 1]");
    c.local_damping = t->number_or("local_damping", c.local_damping);
    c.fe_damping = t->number_or("fe_damping", c.fe_damping);
    c.fe_subcycles = static_cast<int>(t->integer_or("fe_subcycles", c.fe_subcycles));
    c.settle_damping = t->number_or("settle_damping", c.settle_damping);
    c.settle_speed = t->number_or("settle_speed", c.settle_speed);
    c.settle_ratio = t->number_or("settle_ratio", c.settle_ratio);
    c.settle_max_steps = t->integer_or("settle_max_steps", c.settle_max_steps);
    c.servo_gain = t->number_or("servo_gain", c.servo_gain);
    c.skin = t->number_or("skin", c.skin);
    if (!(c.skin >= 0.0 && c.skin < 0.1)) t->fail("skin", "must be in [0, 0.1) m (0: automatic)");
    c.adaptive_skin = t->number_or("adaptive_skin", c.adaptive_skin);
    if (!(c.adaptive_skin >= 0.0 && c.adaptive_skin <= 1000.0)) t->fail("adaptive_skin", "must be in [0, 1000] skins (0: off)");
    c.threads = static_cast<int>(t->integer_or("threads", c.threads));
    if (c.steps_per_cycle < 20 || c.steps_per_cycle > 10000000) t->fail("steps_per_cycle", "must be in [20, 1e7]");
    for (const auto& [k, v] : {std::pair{"local_damping", c.local_damping}, std::pair{"fe_damping", c.fe_damping},
                               std::pair{"settle_damping", c.settle_damping}})
      if (!(v >= 0.0 && v < 1.0)) t->fail(k, "must be in [0, 1)");
    if (c.fe_subcycles < 0 || c.fe_subcycles > 1000) t->fail("fe_subcycles", "must be in [1, 1000] (0: automatic)");
    if (!(c.settle_speed > 0.0)) t->fail("settle_speed", "must be > 0 (m/s)");
    if (!(c.settle_ratio > 0.0)) t->fail("settle_ratio", "must be > 0");
    if (c.settle_max_steps < 1) t->fail("settle_max_steps", "must be >= 1");
    if (!(c.servo_gain > 0.0 && c.servo_gain <= 1.0)) t->fail("servo_gain", "must be in (0, 1]");
    if (c.threads < 0) t->fail("threads", "must be >= 0 (0: automatic)");
    t->finish();
  }
  if (auto t = top.table("output")) {
    if (t->has("snapshots")) c.snapshots = t->integers("snapshots");
    if (t->has("hysteresis")) c.hysteresis = t->integers("hysteresis");
    c.hysteresis_samples = static_cast<int>(t->integer_or("hysteresis_samples", c.hysteresis_samples));
    c.vtk = t->boolean_or("vtk", c.vtk);
    for (std::int64_t n : c.snapshots)
      if (n < 1) t->fail("snapshots", "cycle numbers must be >= 1");
    for (std::int64_t n : c.hysteresis)
      if (n < 1) t->fail("hysteresis", "cycle numbers must be >= 1");
    if (c.hysteresis_samples < 4 || c.hysteresis_samples > 10000) t->fail("hysteresis_samples", "must be in [4, 10000]");
    t->finish();
  }
  top.finish();
  std::sort(c.snapshots.begin(), c.snapshots.end());
  std::sort(c.hysteresis.begin(), c.hysteresis.end());
  return c;
}

}  // namespace ts::sim
