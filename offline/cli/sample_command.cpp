#include <filesystem>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/checkpoint_flags.hpp"
#include "cli/commands.hpp"
#include "common/input.hpp"
#include "dem/output.hpp"
#include "dem/picture.hpp"
#include "track/sample_config.hpp"

namespace ts::cli {

// A sample that is not prepared (surface not level, unit weight off the target): its files are
// written, the reason printed, and the command exits with this code unless --keep.
inline constexpr int kExitNotPrepared = 4;

Runner add_sample_command(CLI::App& app) {
  struct Options {
    std::string config, out;
    bool quiet = false, no_vtk = false, keep = false, forces = false;
    int threads = 0;
    long long seed = -1;
    io::CheckpointOptions checkpoint;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "sample", "Generate a ballast sample: grains from a sieve table, placed level and compacted in lifts");
  sub->add_option("--config", o->config, "Sample config (TOML); omit for the seed paper's defaults");
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_option("--seed", o->seed, "Random seed (overrides sample.seed)");
  sub->add_option("--threads", o->threads, "OpenMP threads");
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  sub->add_flag("--keep", o->keep,
                "Accept a sample that is not prepared (surface range or unit weight outside the limits): exit 0");
  sub->add_flag("--forces", o->forces, "Draw the contact forces in DIR/sample.svg");
  add_checkpoint_flags(sub, o->checkpoint, "steps");
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    const std::string source = o->config.empty() ? std::string("defaults") : o->config;
    track::SampleConfig c = o->config.empty() ? track::SampleConfig{} : track::load_sample_config(o->config);
    if (o->seed >= 0) c.seed = static_cast<std::uint64_t>(o->seed);
    if (o->threads > 0) c.threads = o->threads;
    std::vector<std::string> inputs;
    if (!o->config.empty()) inputs.push_back(o->config);
    arm_checkpoint(o->checkpoint, inputs);
    track::PrepareOptions po;
    po.dir = o->out;
    po.checkpoint = o->checkpoint;
    if (po.checkpoint.every == 0) po.checkpoint.every = 20000;  // a few seconds of work
    po.progress = !o->quiet;
    std::filesystem::create_directories(o->out);
    dem::World w;
    track::SampleReport r;
    bool finished = false;
    try {
      r = track::prepare_sample(
          c, w,
          [&](const std::string& line) {
            if (!o->quiet) std::fprintf(stderr, "%s\n", line.c_str());
          },
          po, &finished);
    } catch (const std::invalid_argument& e) {
      throw io::InputError(source + ": " + e.what());
    }
    if (!finished) return stopped_early("sample", o->out);
    track::write_sample(o->out, c, w, r);
    dem::OutputWriter out(o->out, !o->no_vtk, w.bonds.size() > 0);
    out.write_step(w);
    out.write_vtk(w);  // a no-op without ParaView output
    out.write_contacts(w);
    out.flush();
    dem::PictureOptions pic;
    pic.forces = o->forces;
    char title[200];
    std::snprintf(title, sizeof title, "seed %llu, %s: %.4g kN/m^3 over the mean surface %.1f mm, range %.1f mm",
                  static_cast<unsigned long long>(c.seed), c.kind == track::GrainKind::Bonded ? "bonded" : "clumped",
                  r.unit_weight_mean_surface / 1e3, 1e3 * r.surface.mean, 1e3 * r.surface.inner_range());
    pic.title = title;
    dem::write_picture(o->out + "/sample.svg", w, pic);
    std::printf("sample: unit weight %.4g kN/m^3 over the mean surface %.1f mm (target %.4g; %.4g at the probe plate), "
                "porosity %.3f, surface %.1f..%.1f mm, d50 %.2f mm (target %.2f), "
                "%zu grains, %zu discs, %zu bonds, %zu broken while preparing\n",
                r.unit_weight_mean_surface / 1e3, 1e3 * r.surface.mean, c.unit_weight / 1e3, r.unit_weight / 1e3,
                r.porosity_mean_surface, 1e3 * r.surface.min, 1e3 * r.surface.max, r.d50_sample * 1e3,
                r.d50_target * 1e3, r.grains.size(), r.discs, r.bonds, r.bonds_broken);
    std::printf("sample: scene %s/sample.toml (run it with tracksettle-offline dem), report %s/sample.json, "
                "picture %s/sample.svg, ParaView %s/vtk/discs.pvd\n",
                o->out.c_str(), o->out.c_str(), o->out.c_str(), o->out.c_str());
    if (!r.prepared) {
      std::fprintf(stderr, "sample: NOT PREPARED: %s%s\n", r.not_prepared.c_str(),
                   o->keep ? " (kept: --keep)" : " (files written; rerun with --keep to accept it)");
      if (!o->keep) return kExitNotPrepared;
    }
    return 0;
  };
}

}  // namespace ts::cli
