// Scene files (TOML, SI units) -> a World ready to run. Schema: see offline/dem/README.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <string_view>

#include "dem/world.hpp"

namespace ts::io {
class Table;
}

namespace ts::dem {

struct RunSettings {
  std::int64_t steps = 0;
  std::int64_t output_every = 1000;
  std::int64_t vtk_every = 0;  // 0 = same as output_every; < 0 = no ParaView output
};

// A Love-Weber measurement rectangle written to stress.csv at output steps.
struct MeasureRegion {
  std::string name;
  double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
};

// A monitor (LAMMPS `fix print`-like): chosen discs, walls and clumps written to monitor.csv
// every `every` steps, for time histories finer than the output rows.
struct Monitor {
  std::string name;
  std::vector<std::int32_t> disc_tags;
  std::vector<std::size_t> walls;   // indices
  std::vector<std::size_t> clumps;  // indices
  std::int64_t every = 1;
};

struct Scene {
  World world;
  RunSettings run;
  std::vector<MeasureRegion> measures;
  std::vector<Monitor> monitors;
  std::string file;
};

// Readers shared by every file that builds a world (scenes, sample configs); they throw
// io::InputError naming the key. `stiffness_mode` = "contact" | "ball"; `stiffness_unit` =
// "N/m^3" (default) | "N/m", true for the per-bond reading.
StiffnessMode read_stiffness_mode(const io::Table& t, std::string_view fallback);
bool read_bond_stiffness_per_bond(const io::Table& t);
// The contact coefficients every sub-model of the contact law declares (contact_law.hpp), read
// by their declared keys, defaults and ranges: a [[material]]'s, and a [[wall]]'s (a wall's
// own damping ratios and rolling friction are optional: absent, the disc's are used).
void read_contact_coefficients(const io::Table& t, Material& m);
void read_contact_coefficients(const io::Table& t, Wall& w);

// Parses and validates a scene file. Throws io::InputError naming the key path on bad input.
// The returned world is not yet initialized.
Scene load_scene(const std::string& file);

}  // namespace ts::dem
