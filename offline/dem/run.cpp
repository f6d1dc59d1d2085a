#include "dem/run.hpp"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <istream>
#include <ostream>

#include "common/checkpoint.hpp"
#include "common/input.hpp"
#include "common/stage_runner.hpp"
#include "dem/output.hpp"

namespace ts::dem {

void initialize_scene(Scene& scene) {
  try {
    scene.world.initialize();
  } catch (const std::invalid_argument& e) {
    throw io::InputError(scene.file + ": " + e.what());
  }
}

namespace {
// The checkpoint of a DEM scene (common/checkpoint.hpp, common/stage_runner.hpp); layout 3 added
// break causes, driven degrees of freedom, clump loads and rolling-resistance history; layout 4
// the stage runner's position before the world; layout 5 the ledger's mass_change term;
// layout 6 its lost term and the discs the domain retired; 7 the walls' surface ids.
constexpr char kMagic[9] = "TSDEMCK8";
}  // namespace

RunSummary run_scene(Scene& scene, const RunOptions& options) {
  World& w = scene.world;
  initialize_scene(scene);
  const RunSettings& rs = scene.run;
  const std::int64_t vtk_every = rs.vtk_every == 0 ? rs.output_every : rs.vtk_every;
  const bool vtk = options.vtk && vtk_every > 0;
  run::Options ro;
  ro.dir = options.out_dir;
  ro.magic = kMagic;
  ro.checkpoint = options.checkpoint;
  ro.checkpoint_every = options.checkpoint.every > 0 ? options.checkpoint.every : (vtk ? vtk_every : 10 * rs.output_every);
  ro.save = [&](std::ostream& o) { w.save(o); };
  ro.load = [&](std::istream& in) { w.load(in); };
  ro.progress = options.progress ? "steps" : "";
  ro.progress_total = rs.steps;
  run::Runner runner(ro);
  run::Stage one;  // one stage; its step and outputs are set below, once the outputs exist
  one.name = "run";
  one.steps = rs.steps;
  runner.add(std::move(one));
  const bool resumed = runner.restore();
  const std::int64_t done = resumed ? w.step_index() : 0;
  OutputWriter out(options.out_dir, vtk, w.bonds.size() > 0, !w.servos.empty(), scene.measures,
                   resumed ? done : -1, w.time(), resumed ? w.bond_events.size() : 0, w.clumps.size() > 0);
  if (options.progress) {
    std::fprintf(stderr,
                 "dem: %zu discs, %zu walls, dt = %.4g s (stable-step estimate %.4g s), "
                 "skin = %.3g m, %d thread(s), %lld steps\n",
                 w.discs.size(), w.walls.size(), w.dt(), w.dt_estimate(), w.skin(),
                 w.threads(),
                 static_cast<long long>(rs.steps));
  }
  if (options.progress) {
    for (std::size_t c = 0; c < w.clumps.size(); ++c) {
      std::fprintf(stderr, "dem: clump %lld: %d discs, mass %.6g kg/m, inertia %.6g kg m^2/m, centroid (%.6g, %.6g) m\n",
                   static_cast<long long>(w.clumps.id[c]), w.clumps.member_start[c + 1] - w.clumps.member_start[c],
                   w.clumps.mass[c], w.clumps.inertia[c], w.clumps.x[c], w.clumps.y[c]);
    }
    for (const BodyLoad& l : w.loads)
      std::fprintf(stderr, "dem: load on %s %lld: (%.6g, %.6g) N/m, %.6g N m/m x %s\n", l.clump >= 0 ? "clump" : "disc",
                   static_cast<long long>(l.clump >= 0 ? w.clumps.id[static_cast<std::size_t>(l.clump)]
                                                       : w.discs.id[w.index_of_tag(l.disc_tag)]),
                   l.fx, l.fy, l.moment, l.history.describe().c_str());
  }
  if (resumed && options.progress)
    std::fprintf(stderr, "dem: resuming at step %lld of %lld (t = %.6g s)\n", static_cast<long long>(done),
                 static_cast<long long>(rs.steps), w.time());
  out.set_monitors(scene.monitors);
  if (!resumed) {
    out.write_monitors(w);
    out.write_step(w);
    if (vtk) out.write_vtk(w);
  }
  run::Stage& stage = runner.stage(0);
  stage.step = [&] { w.step(); };
  stage.observe = [&](std::int64_t k, bool last) {
    out.write_monitors(w);
    if (k % rs.output_every == 0 || last) out.write_step(w);
    if (vtk && (k % vtk_every == 0 || last)) out.write_vtk(w);
  };
  runner.options().before_checkpoint = [&] {
    out.write_events(w);  // the checkpoint takes every event so far as written
    out.flush();
  };
  const run::Result rr = runner.run();
  const bool finished = rr.finished;
  if (finished) out.write_contacts(w);
  out.write_events(w);
  out.flush();
  const double seconds = rr.seconds;
  const std::int64_t ran = rr.steps;

  RunSummary s;
  s.resumed_from = resumed ? done : -1;
  s.vtk = vtk;
  s.finished = finished;
  s.steps = ran;
  s.dt = w.dt();
  s.wall_seconds = seconds;
  s.disc_steps_per_second =
      seconds > 0 ? static_cast<double>(ran) * static_cast<double>(w.discs.size()) / seconds
                  : 0.0;
  s.contacts = w.active_contacts();
  s.wall_contacts = w.active_wall_contacts();
  s.rebuilds = w.rebuilds();
  if (w.settings.track_energy) {
    const EnergyLedger e = w.energy();
    s.energy_balance = e.balance() / e.scale();
  }
  std::ofstream json(options.out_dir + "/run.json");
  json << "{\n  \"scene\": \"" << scene.file << "\",\n  \"discs\": " << w.discs.size()
       << ",\n  \"walls\": " << w.walls.size() << ",\n  \"steps\": " << s.steps
       << ",\n  \"dt_s\": " << s.dt << ",\n  \"wall_seconds\": " << s.wall_seconds
       << ",\n  \"disc_steps_per_second\": " << s.disc_steps_per_second
       << ",\n  \"contacts\": " << s.contacts << ",\n  \"wall_contacts\": " << s.wall_contacts
       << ",\n  \"rebuilds\": " << s.rebuilds << ",\n  \"energy_balance_relative\": "
       << s.energy_balance << ",\n  \"step\": " << w.step_index() << ",\n  \"resumed_from\": " << s.resumed_from
       << ",\n  \"finished\": " << (s.finished ? "true" : "false") << ",\n  \"clumps\": [";
  for (std::size_t c = 0; c < w.clumps.size(); ++c) {
    json << (c ? ", " : "") << "{\"id\": " << w.clumps.id[c] << ", \"members\": "
         << w.clumps.member_start[c + 1] - w.clumps.member_start[c] << ", \"mass_kg_per_m\": " << w.clumps.mass[c]
         << ", \"inertia_kg_m2_per_m\": " << w.clumps.inertia[c] << ", \"x\": " << w.clumps.x[c] << ", \"y\": " << w.clumps.y[c]
         << "}";
  }
  // Discs the domain retired (solver.domain), each once, with where and when it left.
  json << "],\n  \"lost_discs\": [";
  for (std::size_t k = 0; k < w.lost.size(); ++k) {
    const LostDisc& l = w.lost[k];
    json << (k ? ", " : "") << "{\"id\": " << l.id << ", \"step\": " << l.step << ", \"time_s\": " << l.time << ", \"x\": " << l.x
         << ", \"y\": " << l.y << ", \"vx\": " << l.vx << ", \"vy\": " << l.vy << ", \"energy_j\": " << l.energy
         << ", \"bonds\": " << l.bonds << "}";
  }
  json << "]\n}\n";
  if (options.progress && !w.lost.empty())
    std::fprintf(stderr, "dem: %zu disc(s) left the domain and were retired (run.json lost_discs)\n", w.lost.size());
  return s;
}

}  // namespace ts::dem
