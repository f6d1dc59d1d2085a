#include "cli/checkpoint_flags.hpp"

#include <csignal>
#include <cstdio>

#include "common/input.hpp"

namespace ts::cli {
namespace {
volatile int g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }
}  // namespace

void add_checkpoint_flags(CLI::App* sub, io::CheckpointOptions& c, const char* unit, const char* stop_unit) {
  sub->add_flag("--resume", c.resume, "Continue from DIR/checkpoint.bin (written for the same input file)");
  sub->add_option("--checkpoint-every", c.every,
                  std::string("Checkpoint every N ") + unit + " (default: with each ParaView frame)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--stop-after", c.stop_after, std::string("Stop after N ") + (stop_unit ? stop_unit : unit) + " of this run, checkpointed")
      ->check(CLI::NonNegativeNumber);
}

void arm_checkpoint(io::CheckpointOptions& c, const std::vector<std::string>& input_files) {
  // The input file and the build: a checkpoint's raw state is only read back by the code that
  // wrote it.
  c.fingerprint = io::files_fingerprint(input_files) + "@" + TRACKSETTLE_VERSION;
  c.stop = &g_stop;
  std::signal(SIGINT, on_stop_signal);  // a batch scheduler's notice: checkpoint and stop
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGHUP, on_stop_signal);   // the terminal went away: checkpoint rather than die
}

int stopped_early(const char* command, const std::string& out_dir) {
  std::printf("%s: stopped before the end; checkpoint in %s/checkpoint.bin: rerun with --resume to continue\n", command,
              out_dir.c_str());
  return g_stop ? 130 : 0;
}

}  // namespace ts::cli
