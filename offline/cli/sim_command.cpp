#include <cstdio>
#include <memory>
#include <string>

#include "cli/checkpoint_flags.hpp"
#include "cli/commands.hpp"
#include "common/input.hpp"
#include "sim/tpsa.hpp"

namespace ts::cli {

Runner add_sim_command(CLI::App& app) {
  struct Options {
    std::string config, out, db;
    long long cycles = 0;
    bool quiet = false;
    int threads = 0;
    io::CheckpointOptions checkpoint;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "sim", "Run the coupled DEM-FEM model of the TPSA test: a ballast sample on an FE subgrade, cyclic plate load");
  sub->add_option("--config", o->config, "Track model (TRACK.toml; offline/sim/README.md)")->required();
  sub->add_option("--out", o->out, "Output directory (created if missing)")->required();
  sub->add_option("--cycles", o->cycles, "Load cycles (overrides load.cycles)")->check(CLI::PositiveNumber);
  sub->add_option("--db", o->db, "Results database to append the run to (default DIR/results.sqlite)");
  sub->add_option("--threads", o->threads, "OpenMP threads (overrides numerics.threads)")->check(CLI::NonNegativeNumber);
  sub->add_flag("--quiet", o->quiet, "No progress output");
  // Read by main() before the OpenMP runtime starts (it restarts the program with the setting).
  sub->add_flag("--dedicated")->description(
      "This run has the machine to itself: threads wait by spinning longer (GOMP_SPINCOUNT 10000; "
                "1.75x faster on 2 threads here, 3x slower if another run shares the cores)");
  add_checkpoint_flags(sub, o->checkpoint, "cycles", "cycles' worth of steps (steps_per_cycle each, settling included)");
  sub->footer(
      "Exit codes: 0 done; 2 a bad config or option (the message names the key); 3 the model became unstable; "
      "5 the ballast or the subgrade failed (the run is stored with status \"failed\"); 130 stopped by a signal "
      "(checkpointed: rerun with --resume).");
  return [sub, o]() -> int {
    if (!sub->parsed()) return -1;
    const sim::TrackConfig c = sim::load_track_config(o->config);
    sim::SimOptions s;
    s.out_dir = o->out;
    s.db_path = o->db;
    s.cycles = o->cycles;
    s.progress = !o->quiet;
    s.threads = o->threads;
    s.checkpoint = o->checkpoint;
    // The flags count cycles; the runner counts steps (the settling stage's count too).
    s.checkpoint_every_cycles = o->checkpoint.every;
    s.checkpoint.every = 0;
    s.checkpoint.stop_after = o->checkpoint.stop_after * c.steps_per_cycle;
    arm_checkpoint(s.checkpoint, {o->config, c.sample});
    const sim::SimSummary r = sim::run_sim(c, s);
    std::printf("sim: run %s: %lld cycles, plate settlement %.4g mm, ballast axial strain %.4g %%, broken bonds %.4g %% "
                "(dt %.4g s, DEM mass scale %.4g, FE subcycles %d), %.1f s wall; results in %s and %s/cycles.csv\n",
                r.run_id.c_str(), static_cast<long long>(r.cycles_done), r.settlement_mm, r.axial_strain_pct,
                100.0 * r.broken_bond_fraction, r.dt, r.mass_scale, r.fe_subcycles, r.wall_s, r.db_path.c_str(), o->out.c_str());
    if (!r.failure.empty()) {
      // Not an error of the input: the model ran and the ballast failed. Exit 5 tells a campaign
      // script so; the cycles up to the failure are stored with status "failed".
      std::fprintf(stderr, "sim: the ballast failed: %s; the run is stored with status \"failed\" (fit --db skips it)\n",
                   r.failure.c_str());
      return 5;
    }
    return r.finished ? 0 : stopped_early("sim", o->out);
  };
}

}  // namespace ts::cli
