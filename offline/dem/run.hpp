// Runs a scene end to end: initialize, step with progress, write outputs and a summary.
#pragma once

#include <string>

#include "common/checkpoint.hpp"
#include "dem/scene.hpp"

namespace ts::dem {

struct RunOptions {
  std::string out_dir;
  bool vtk = true;
  bool progress = true;
  // Checkpoint OUT/checkpoint.bin every checkpoint.every steps (0: with each ParaView frame, or
  // every 10 x output_every without ParaView output), at a stop and at the end.
  io::CheckpointOptions checkpoint;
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
  std::int64_t resumed_from = -1;  // step the run continued from (-1: from the start)
  bool finished = true;            // false: stopped early (resumable)
  bool vtk = false;                // ParaView files were written
};

// Converts set-up errors found by World::initialize into InputErrors naming the scene.
void initialize_scene(Scene& scene);
RunSummary run_scene(Scene& scene, const RunOptions& options);

}  // namespace ts::dem
