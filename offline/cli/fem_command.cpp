#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/checkpoint_flags.hpp"
#include "cli/commands.hpp"
#include "common/input.hpp"
#include "fem/case.hpp"

namespace ts::cli {

Runner add_fem_command(CLI::App& app) {
  struct Options {
    std::string file, out;
    bool quiet = false, no_vtk = false;
    io::CheckpointOptions checkpoint;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("fem", "Run the plane-strain Mohr-Coulomb FE subgrade on a case file");
  sub->add_option("--case", o->file, "Case file (TOML: mesh, material, boundary, load, solver)")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  add_checkpoint_flags(sub, o->checkpoint, "loading steps");
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    fem::Case c = fem::load_case(o->file);
    if (o->no_vtk) c.vtk = false;
    fem::RunOptions ro;
    ro.quiet = o->quiet;
    ro.checkpoint = o->checkpoint;
    std::vector<std::string> inputs{o->file};
    for (const fem::Load& l : c.loads)
      if (!l.history_file.empty()) inputs.push_back(l.history_file);
    arm_checkpoint(ro.checkpoint, inputs);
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
    return r.finished ? 0 : stopped_early("fem", o->out);
  };
}

}  // namespace ts::cli
