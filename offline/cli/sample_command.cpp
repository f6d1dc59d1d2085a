#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "common/input.hpp"
#include "dem/output.hpp"
#include "track/sample_config.hpp"

namespace ts::cli {

Runner add_sample_command(CLI::App& app) {
  struct Options {
    std::string config, out;
    bool quiet = false, no_vtk = false;
    int threads = 0;
    long long seed = -1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "sample", "Generate a ballast sample: grains from a sieve table, rained and compacted in lifts");
  sub->add_option("--config", o->config, "Sample config (TOML); omit for the seed paper's defaults");
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_option("--seed", o->seed, "Random seed (overrides sample.seed)");
  sub->add_option("--threads", o->threads, "OpenMP threads");
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--no-vtk", o->no_vtk, "Skip ParaView output");
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    track::SampleConfig c = o->config.empty() ? track::SampleConfig{} : track::load_sample_config(o->config);
    if (o->seed >= 0) c.seed = static_cast<std::uint64_t>(o->seed);
    if (o->threads > 0) c.threads = o->threads;
    dem::World w;
    track::SampleReport r;
    try {
      r = track::prepare_sample(c, w, [&](const std::string& line) {
        if (!o->quiet) std::fprintf(stderr, "%s\n", line.c_str());
      });
    } catch (const std::invalid_argument& e) {
      throw io::InputError((o->config.empty() ? std::string("defaults") : o->config) + ": " + e.what());
    }
    track::write_sample(o->out, c, w, r);
    dem::OutputWriter out(o->out, !o->no_vtk, w.bonds.size() > 0);
    out.write_step(w);
    out.write_vtk(w);  // a no-op without ParaView output
    out.write_contacts(w);
    out.flush();
    std::printf("sample: unit weight %.4g kN/m^3 (target %.4g), porosity %.3f, d50 %.2f mm (target %.2f), "
                "%zu grains, %zu discs, %zu bonds, %zu broken while preparing\n",
                r.unit_weight / 1e3, c.unit_weight / 1e3, r.porosity, r.d50_sample * 1e3,
                r.d50_target * 1e3, r.grains.size(), r.discs, r.bonds, r.bonds_broken);
    std::printf("sample: scene %s/sample.toml (run it with tracksettle-offline dem), report %s/sample.json, "
                "ParaView %s/vtk/discs.pvd\n", o->out.c_str(), o->out.c_str(), o->out.c_str());
    return 0;
  };
}

}  // namespace ts::cli
