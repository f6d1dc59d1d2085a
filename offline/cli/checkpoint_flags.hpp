// The checkpoint flags of the long-running commands (dem, fem): --checkpoint-every,
// --stop-after, --resume; SIGINT/SIGTERM checkpoint and stop (exit 130).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/checkpoint.hpp"

namespace ts::cli {

// `unit` names the steps in the help ("steps", "loading steps"); `stop_unit`, where given, what
// --stop-after counts (the sim counts cycles but stops after a number of steps).
void add_checkpoint_flags(CLI::App* sub, io::CheckpointOptions& c, const char* unit, const char* stop_unit = nullptr);
// Before the run: the input's fingerprint, and the signal handlers that ask for a stop.
// The fingerprint covers every input file (the scene or case and the history files it reads)
// and the build.
void arm_checkpoint(io::CheckpointOptions& c, const std::vector<std::string>& input_files);
// After a run that stopped early: says how to go on; 130 after a signal, else 0.
int stopped_early(const char* command, const std::string& out_dir);

}  // namespace ts::cli
