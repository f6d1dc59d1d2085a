#include "track/sample_config.hpp"

#include <stdexcept>

#include "common/input.hpp"
#include "dem/scene.hpp"

namespace ts::track {

SampleConfig load_sample_config(const std::string& file) {
  const toml::table root_table = io::parse_toml_file(file);
  io::Table root(root_table, "", file);
  SampleConfig c;
  if (auto t = root.table("sample")) {
    c.width = t->number_or("width", c.width);
    c.height = t->number_or("height", c.height);
    c.layer = t->number_or("layer", c.layer);
    c.unit_weight = t->number_or("unit_weight", c.unit_weight);
    if (t->has("grain_density")) {
      auto rho = t->number_or_word("grain_density", "2d_equivalent", 0.0);
      c.grain_density = rho ? *rho : 0.0;
      if (rho && !(*rho > 0.0)) t->fail("grain_density", "must be > 0 (kg/m^3) or \"2d_equivalent\"");
    }
    c.porosity_2d = t->number_or("porosity_2d", c.porosity_2d);
    const std::int64_t seed = t->integer_or("seed", 1);
    if (seed < 0) t->fail("seed", "must be >= 0");
    c.seed = static_cast<std::uint64_t>(seed);
    const std::string kind = t->string_or("kind", "bonded");
    if (kind == "bonded") {
      c.kind = GrainKind::Bonded;
    } else if (kind == "clumped") {
      c.kind = GrainKind::Clumped;
    } else {
      t->fail("kind", "must be \"bonded\" (breakable clusters) or \"clumped\" (rigid)");
    }
    if (t->has("templates")) {
      const std::vector<std::string> names = t->strings("templates");
      if (names.empty()) t->fail("templates", "expected a non-empty array of template names");
      for (const std::string& name : names) {
        try {
          c.templates.push_back(template_index(name));
        } catch (const std::invalid_argument& e) {
          t->fail("templates", e.what());
        }
      }
    }
    t->finish();
  }
  if (auto t = root.table("psd")) {
    std::vector<double> sieve = t->numbers("sieve_mm"), pass = t->numbers("passing_pct");
    if (sieve.size() != pass.size()) t->fail("passing_pct", "needs one value per sieve in sieve_mm");
    c.psd.size.clear();
    c.psd.passing.clear();
    for (double s : sieve) c.psd.size.push_back(s * 1e-3);
    for (double p : pass) c.psd.passing.push_back(p / 100.0);
    try {
      c.psd.validate();
    } catch (const std::invalid_argument& e) {
      t->fail("sieve_mm", e.what());
    }
    t->finish();
  }
  if (auto t = root.table("fill")) {
    c.fill.r_min = t->number_or("r_min", c.fill.r_min);
    c.fill.r_max = t->number_or("r_max", c.fill.r_max);
    c.fill.max_discs = static_cast<int>(t->integer_or("max_discs", c.fill.max_discs));
    if (!(c.fill.r_min > 0.0)) t->fail("r_min", "must be > 0 (m)");
    if (!(c.fill.r_max >= c.fill.r_min)) t->fail("r_max", "must be >= r_min (m)");
    if (c.fill.max_discs < 1) t->fail("max_discs", "must be >= 1");
    t->finish();
  }
  if (auto t = root.table("material")) {
    c.kn = t->number_or("kn", c.kn);
    c.ks = t->number_or("ks", c.ks);
    c.friction = t->number_or("friction", c.friction);
    c.stiffness_mode = dem::read_stiffness_mode(*t, "ball");
    t->finish();
  }
  if (auto t = root.table("walls")) {
    c.wall_kn = t->number_or("kn", c.wall_kn);
    c.wall_ks = t->number_or("ks", c.wall_ks);
    c.wall_friction = t->number_or("friction", c.wall_friction);
    t->finish();
  }
  if (auto t = root.table("bonds")) {
    c.bond_kn = t->number_or("kn", c.bond_kn);
    c.bond_ks = t->number_or("ks", c.bond_ks);
    c.bond_stiffness_per_bond = dem::read_bond_stiffness_per_bond(*t);
    c.bond_tensile = t->number_or("tensile_strength", c.bond_tensile);
    c.bond_shear = t->number_or("shear_strength", c.bond_shear);
    c.bond_radius_multiplier = t->number_or("radius_multiplier", c.bond_radius_multiplier);
    t->finish();
  }
  if (auto t = root.table("preparation")) {
    c.local_damping = t->number_or("local_damping", c.local_damping);
    c.preparation_friction = t->number_or("friction", c.preparation_friction);
    c.deposition_friction = t->number_or("deposition_friction", c.deposition_friction);
    c.compaction_speed = t->number_or("compaction_speed", c.compaction_speed);
    c.max_compaction_stress = t->number_or("max_compaction_stress", c.max_compaction_stress);
    c.compaction_cycles = static_cast<int>(t->integer_or("compaction_cycles", c.compaction_cycles));
    c.probe_stress = t->number_or("probe_stress", c.probe_stress);
    c.settle_speed = t->number_or("settle_speed", c.settle_speed);
    c.settle_min_time = t->number_or("settle_min_time", c.settle_min_time);
    c.settle_max_time = t->number_or("settle_max_time", c.settle_max_time);
    c.threads = static_cast<int>(t->integer_or("threads", 0));
    c.mass_scaling_dt = t->number_or("mass_scaling_dt", c.mass_scaling_dt);
    c.surface_range_d50 = t->number_or("surface_range_d50", c.surface_range_d50);
    c.unit_weight_tolerance = t->number_or("unit_weight_tolerance", c.unit_weight_tolerance);
    t->finish();
  }
  root.finish();
  try {
    validate(c);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(file + ": " + e.what());
  }
  return c;
}

}  // namespace ts::track
