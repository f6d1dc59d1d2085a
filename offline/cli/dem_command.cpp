#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/checkpoint_flags.hpp"
#include "cli/commands.hpp"
#include "dem/run.hpp"

namespace ts::cli {

Runner add_dem_command(CLI::App& app) {
  struct Options {
    std::string scene, out;
    bool quiet = false, no_vtk = false;
    int threads = 0;
    io::CheckpointOptions checkpoint;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("dem", "Run a 2D DEM scene (discs, walls) from a TOML file");
  sub->add_option("--scene", o->scene, "Scene file (TOML)")->required();
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_option("--threads", o->threads, "OpenMP threads (overrides solver.threads)");
  sub->add_flag("--quiet", o->quiet, "No progress output");
  // Read by main() before the OpenMP runtime starts (it restarts the program with the setting).
  sub->add_flag("--dedicated")->description(
      "This run has the machine to itself: threads wait by spinning longer (GOMP_SPINCOUNT 10000; "
                "1.75x faster on 2 threads here, 3x slower if another run shares the cores)");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  add_checkpoint_flags(sub, o->checkpoint, "steps");
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    dem::Scene scene = dem::load_scene(o->scene);
    if (o->threads > 0) scene.world.settings.threads = o->threads;
    dem::RunOptions opts;
    opts.out_dir = o->out;
    opts.vtk = !o->no_vtk;
    opts.progress = !o->quiet;
    opts.checkpoint = o->checkpoint;
    std::vector<std::string> inputs{o->scene};
    for (const dem::BodyLoad& l : scene.world.loads)
      if (!l.history.file.empty()) inputs.push_back(l.history.file);
    for (const dem::VelocityDrive& d : scene.world.drives)
      if (!d.history.file.empty()) inputs.push_back(d.history.file);
    arm_checkpoint(opts.checkpoint, inputs);
    const dem::RunSummary s = dem::run_scene(scene, opts);
    std::printf("dem: %lld steps, dt %.4g s, %.3f s wall, %.4g disc-steps/s, %zu contacts, "
                "%zu wall contacts, %lld rebuilds, energy balance %.3g (relative)\n",
                static_cast<long long>(s.steps), s.dt, s.wall_seconds, s.disc_steps_per_second,
                s.contacts, s.wall_contacts, static_cast<long long>(s.rebuilds), s.energy_balance);
    if (s.vtk)
      std::printf("dem: outputs in %s (CSV), ParaView: open %s/vtk/discs.pvd\n", o->out.c_str(), o->out.c_str());
    else
      std::printf("dem: outputs in %s (CSV; no ParaView files)\n", o->out.c_str());
    return s.finished ? 0 : stopped_early("dem", o->out);
  };
}

}  // namespace ts::cli
