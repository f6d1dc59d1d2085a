// Runs a scene end to end: initialize, step with progress, write outputs and a summary.
#pragma once

#include <string>

#include "dem/scene.hpp"

namespace ts::dem {

struct RunOptions {
  std::string out_dir;
  bool vtk = true;
  bool progress = true;
};

struct RunSummary {
  std::int64_t steps = 0;
  double dt = 0.0;
  double wall_seconds = 0.0;
  double disc_steps_per_second = 0.0;
  std::size_t contacts = 0;
  std::size_t wall_contacts = 0;
  std::int64_t rebuilds = 0;
  double energy_balance = 0.0;  // ledger balance / ledger scale at the end
};

// Converts set-up errors found by World::initialize into InputErrors naming the scene.
void initialize_scene(Scene& scene);
RunSummary run_scene(Scene& scene, const RunOptions& options);

}  // namespace ts::dem
