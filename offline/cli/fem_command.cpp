#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "common/input.hpp"
#include "fem/case.hpp"

namespace ts::cli {
namespace {
volatile int g_fem_stop = 0;
extern "C" void on_fem_signal(int) { g_fem_stop = 1; }
}  // namespace

Runner add_fem_command(CLI::App& app) {
  struct Options {
    std::string file, out;
    bool quiet = false, no_vtk = false, resume = false;
    long long checkpoint_every = 0, stop_after = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("fem", "Run the plane-strain Mohr-Coulomb FE subgrade on a case file");
  sub->add_option("--case", o->file, "Case file (TOML: mesh, material, boundary, load, solver)")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  sub->add_flag("--resume", o->resume, "Continue from DIR/checkpoint.bin (written for the same case file)");
  sub->add_option("--checkpoint-every", o->checkpoint_every, "Checkpoint every N loading steps (default: with each ParaView frame)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--stop-after", o->stop_after, "Stop after N steps of this run, checkpointed (split a long run)")
      ->check(CLI::NonNegativeNumber);
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    fem::Case c = fem::load_case(o->file);
    if (o->no_vtk) c.vtk = false;
    fem::RunOptions ro;
    ro.quiet = o->quiet;
    ro.resume = o->resume;
    ro.checkpoint_every = o->checkpoint_every;
    ro.stop_after = o->stop_after;
    ro.fingerprint = io::file_fingerprint(o->file);
    ro.stop = &g_fem_stop;
    // SIGINT/SIGTERM (a batch scheduler's notice): checkpoint at the next step and stop.
    std::signal(SIGINT, on_fem_signal);
    std::signal(SIGTERM, on_fem_signal);
    fem::RunReport r;
    try {
      r = fem::run_case(c, o->out, ro);
    } catch (const std::invalid_argument& e) {
      throw io::InputError(o->file + ": " + e.what());
    }
    std::printf("fem: %lld static + %lld steps (%lld this run%s), dt %.4g s, %.3g element-steps/s, %d plastic elements, "
                "%.2f s wall; outputs in %s\n",
                static_cast<long long>(r.static_steps), static_cast<long long>(r.total_steps), static_cast<long long>(r.steps),
                r.resumed_from >= 0 ? ", resumed" : "", r.dt, r.element_steps_per_s, r.plastic_points, r.wall_s,
                o->out.c_str());
    if (!r.finished) {
      std::printf("fem: stopped before the end; checkpoint in %s/checkpoint.bin: rerun with --resume to continue\n",
                  o->out.c_str());
      return g_fem_stop ? 130 : 0;
    }
    return 0;
  };
}

}  // namespace ts::cli
