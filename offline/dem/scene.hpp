// Scene files (TOML, SI units) -> a World ready to run. Schema: see offline/dem/README.md.
#pragma once

#include <cstdint>
#include <string>

#include "dem/world.hpp"

namespace ts::dem {

struct RunSettings {
  std::int64_t steps = 0;
  std::int64_t output_every = 1000;
  std::int64_t vtk_every = 0;  // 0 = same as output_every; < 0 = no ParaView output
};

struct Scene {
  World world;
  RunSettings run;
  std::string file;
};

// Parses and validates a scene file. Throws io::InputError naming the key path on bad input.
// The returned world is not yet initialized.
Scene load_scene(const std::string& file);

}  // namespace ts::dem
