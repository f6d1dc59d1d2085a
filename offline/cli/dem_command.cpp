#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "dem/run.hpp"
#include "common/input.hpp"

namespace ts::cli {
namespace {
volatile int g_dem_stop = 0;
extern "C" void on_dem_signal(int) { g_dem_stop = 1; }
}  // namespace

Runner add_dem_command(CLI::App& app) {
  struct Options {
    std::string scene, out;
    bool quiet = false, no_vtk = false, resume = false;
    int threads = 0;
    long long checkpoint_every = 0, stop_after = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("dem", "Run a 2D DEM scene (discs, walls) from a TOML file");
  sub->add_option("--scene", o->scene, "Scene file (TOML)")->required();
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_option("--threads", o->threads, "OpenMP threads (overrides solver.threads)");
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  sub->add_flag("--resume", o->resume, "Continue from DIR/checkpoint.bin (written for the same scene file)");
  sub->add_option("--checkpoint-every", o->checkpoint_every, "Checkpoint every N steps (default: with each ParaView frame)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--stop-after", o->stop_after, "Stop after N steps of this run, checkpointed (split a long run)")
      ->check(CLI::NonNegativeNumber);
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    dem::Scene scene = dem::load_scene(o->scene);
    if (o->threads > 0) scene.world.settings.threads = o->threads;
    dem::RunOptions opts;
    opts.out_dir = o->out;
    opts.vtk = !o->no_vtk;
    opts.progress = !o->quiet;
    opts.resume = o->resume;
    opts.checkpoint_every = o->checkpoint_every;
    opts.stop_after = o->stop_after;
    opts.fingerprint = io::file_fingerprint(o->scene);
    opts.stop = &g_dem_stop;
    std::signal(SIGINT, on_dem_signal);  // checkpoint at the next step and stop
    std::signal(SIGTERM, on_dem_signal);
    const dem::RunSummary s = dem::run_scene(scene, opts);
    std::printf("dem: %lld steps, dt %.4g s, %.3f s wall, %.4g disc-steps/s, %zu contacts, "
                "%zu wall contacts, %lld rebuilds, energy balance %.3g (relative)\n",
                static_cast<long long>(s.steps), s.dt, s.wall_seconds, s.disc_steps_per_second,
                s.contacts, s.wall_contacts, static_cast<long long>(s.rebuilds), s.energy_balance);
    std::printf("dem: outputs in %s (CSV), ParaView: open %s/vtk/discs.pvd\n", o->out.c_str(),
                o->out.c_str());
    if (!s.finished) {
      std::printf("dem: stopped before the end; checkpoint in %s/checkpoint.bin: rerun with --resume to continue\n",
                  o->out.c_str());
      return g_dem_stop ? 130 : 0;
    }
    return 0;
  };
}

}  // namespace ts::cli
