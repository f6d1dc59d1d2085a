#include "dem/run.hpp"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "common/input.hpp"
#include "common/progress.hpp"
#include "dem/output.hpp"

namespace ts::dem {

void initialize_scene(Scene& scene) {
  try {
    scene.world.initialize();
  } catch (const std::invalid_argument& e) {
    throw io::InputError(scene.file + ": " + e.what());
  }
}

RunSummary run_scene(Scene& scene, const RunOptions& options) {
  World& w = scene.world;
  initialize_scene(scene);
  const RunSettings& rs = scene.run;
  const std::int64_t vtk_every = rs.vtk_every == 0 ? rs.output_every : rs.vtk_every;
  const bool vtk = options.vtk && vtk_every > 0;
  OutputWriter out(options.out_dir, vtk, w.bonds.size() > 0, !w.servos.empty(), scene.measures);
  if (options.progress) {
    std::fprintf(stderr,
                 "dem: %zu discs, %zu walls, dt = %.4g s (stable-step estimate %.4g s), "
                 "skin = %.3g m, %d thread(s), %lld steps\n",
                 w.discs.size(), w.walls.size(), w.dt(), w.dt_estimate(), w.skin(),
                 w.settings.threads > 0 ? w.settings.threads : omp_get_max_threads(),
                 static_cast<long long>(rs.steps));
  }
  out.write_step(w);
  if (vtk) out.write_vtk(w);
  io::Progress progress("steps", rs.steps);
  progress.set_enabled(options.progress);
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t k = 1; k <= rs.steps; ++k) {
    w.step();
    const bool last = k == rs.steps;
    if (k % rs.output_every == 0 || last) out.write_step(w);
    if (vtk && (k % vtk_every == 0 || last)) out.write_vtk(w);
    progress.update(k);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.finish(rs.steps);
  out.write_contacts(w);
  out.flush();

  RunSummary s;
  s.steps = rs.steps;
  s.dt = w.dt();
  s.wall_seconds = seconds;
  s.disc_steps_per_second =
      seconds > 0 ? static_cast<double>(rs.steps) * static_cast<double>(w.discs.size()) / seconds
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
       << s.energy_balance << "\n}\n";
  return s;
}

}  // namespace ts::dem
