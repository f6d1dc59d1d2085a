// `tracksettle-offline sim`: the TPSA model's stages on the shared runner, its per-cycle
// records (cycles.csv, hysteresis.csv, the results database), snapshots and plots.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/csv.hpp"
#include "common/input.hpp"
#include "common/progress.hpp"
#include "common/stage_runner.hpp"
#include "common/svg_plot.hpp"
#include "common/vtk.hpp"
#include "dem/output.hpp"
#include "dem/picture.hpp"
#include "fem/case.hpp"
#include "sim/tpsa.hpp"

namespace ts::sim {
namespace {

// The checkpoint of a sim run: the runner's position, the world, the FE model, the interface's
// audit sums, the cycling reference, the per-cycle accumulators and the failure, if any (layout 3:
// the DEM ledger's mass_change term; 4: its lost term, the lost discs, the bonds lost at the
// reference; 5: the walls' surface ids; 6: the discs' extra reach, SolverSettings::adaptive_skin).
constexpr char kMagic[9] = "TSSIMCK6";

// What is accumulated within the cycle in progress (checkpointed with the model).
struct CycleAccum {
  double stress_max = -1e300, stress_min = 1e300;
  double side_stress_sum = 0.0;  // the side walls' measured stress, summed over the cycle's steps
  std::int64_t cycle = 0;  // cycles completed
};

std::string settings_json(const TrackConfig& c, const TpsaModel& m) {
  std::ostringstream j;
  j.precision(10);
  j << "{\"steps_per_cycle\": " << c.steps_per_cycle << ", \"dt_s\": " << m.dt() << ", \"mass_scaling\": "
    << (c.mass_scaling ? "true" : "false") << ", \"mass_scaling_fixed\": " << (c.mass_scaling_fixed ? "true" : "false") << ", \"dt_safety\": " << c.dt_safety << ", \"mass_scale\": " << m.mass_scale() << ", \"skin_m\": " << m.world().skin() << ", \"adaptive_skin\": " << c.adaptive_skin << ", \"local_damping\": " << c.local_damping
    << ", \"fe_damping\": " << c.fe_damping << ", \"fe_subcycles\": " << m.fe_subcycles() << ", \"settle_damping\": "
    << c.settle_damping << ", \"stress_max_pa\": " << c.stress_max << ", \"stress_min_pa\": " << c.stress_min
    << ", \"actuator\": \"" << c.actuator << "\", \"plate_mass_kg_per_m\": " << c.plate_mass << ", \"frequency_hz\": " << c.frequency << ", \"confinement_pa\": " << c.confinement << ", \"plate_width_m\": "
    << m.plate_width() << ", \"discs\": " << m.world().discs.size() << ", \"bonds\": " << m.world().bonds.size()
    << ", \"fe_elements\": " << m.fe().elements() << "}";
  return j.str();
}

// The FE zone as SVG, elements filled by sigma_yy (compression darker; blue to red over the
// zone's range), for the snapshots beside the force chains (the paper's Fig. 4).
void write_fe_syy_svg(const std::string& path, const fem::Model& fe, const std::string& title) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < fe.nodes(); ++i) {
    x0 = std::min(x0, fe.x(static_cast<int>(i)));
    x1 = std::max(x1, fe.x(static_cast<int>(i)));
    y0 = std::min(y0, fe.y(static_cast<int>(i)));
    y1 = std::max(y1, fe.y(static_cast<int>(i)));
  }
  for (std::size_t e = 0; e < fe.elements(); ++e) {
    lo = std::min(lo, fe.element_stress(e)[1]);
    hi = std::max(hi, fe.element_stress(e)[1]);
  }
  const double W = 1000.0, s = W / std::max(1e-12, x1 - x0), H = (y1 - y0) * s;
  std::ostringstream o;
  o.precision(6);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H + 60 << "\">\n<text x=\"5\" y=\"18\" "
    << "font-family=\"sans-serif\" font-size=\"14\">" << io::xml_escape(title) << ": sigma_yy " << lo / 1e3 << " to " << hi / 1e3
    << " kPa (blue: most compressive)</text>\n";
  for (std::size_t e = 0; e < fe.elements(); ++e) {
    const double t = hi > lo ? (fe.element_stress(e)[1] - lo) / (hi - lo) : 0.5;  // 0: most compressive
    const int r = static_cast<int>(255 * t), b = static_cast<int>(255 * (1 - t));
    o << "<polygon fill=\"rgb(" << r << ",80," << b << ")\" stroke=\"#444\" stroke-width=\"0.3\" points=\"";
    for (int nd : fe.mesh().elements[e]) o << (fe.x(nd) - x0) * s << "," << 30 + (y1 - fe.y(nd)) * s << " ";
    o << "\"/>\n";
  }
  o << "</svg>\n";
  std::ofstream f(path + ".tmp");
  f << o.str();
  f.close();
  if (!f) throw std::runtime_error(path + ": cannot write");
  std::filesystem::rename(path + ".tmp", path);
}

// The FE zone's elements as a picture underlay, filled by sigma_yy on a fixed scale from white
// (0 or tension) to dark blue (compression of `full_scale` or more), so snapshots compare.
std::vector<dem::PictureShape> fe_underlay(const fem::Model& fe, double full_scale) {
  std::vector<dem::PictureShape> out;
  out.reserve(fe.elements());
  for (std::size_t e = 0; e < fe.elements(); ++e) {
    const double t = std::clamp(-fe.element_stress(e)[1] / full_scale, 0.0, 1.0);  // 1: most compressive
    char col[40];
    std::snprintf(col, sizeof col, "rgb(%d,%d,%d)", static_cast<int>(255 - 225 * t), static_cast<int>(255 - 190 * t),
                  static_cast<int>(255 - 95 * t));
    dem::PictureShape sh;
    for (int nd : fe.mesh().elements[e]) sh.points.push_back({fe.x(nd), fe.y(nd)});
    sh.fill = col;
    out.push_back(std::move(sh));
  }
  return out;
}

// sigma_yy through the FE zone's depth: per row of elements (by centroid depth below the
// surface), the mean over the row, the most compressive, and the mean over the elements under
// the plate (kPa, compression negative). The paper: "greater mainly around the interface ...
// and decreases with depth".
void write_fe_syy_profile(const std::string& path, const fem::Model& fe, double plate_x0, double plate_x1) {
  struct Row {
    double sum = 0.0, min = 1e300, plate_sum = 0.0;
    int n = 0, plate_n = 0;
  };
  std::map<long long, Row> rows;  // by depth in 0.1 mm
  for (std::size_t e = 0; e < fe.elements(); ++e) {
    double xc = 0.0, yc = 0.0;
    for (int nd : fe.mesh().elements[e])  // the undeformed mesh: rows stay rows
      xc += 0.25 * fe.mesh().x[static_cast<std::size_t>(nd)], yc += 0.25 * fe.mesh().y[static_cast<std::size_t>(nd)];
    const double syy = fe.element_stress(e)[1];
    Row& r = rows[std::llround(-yc * 1e4)];
    r.sum += syy, r.min = std::min(r.min, syy), ++r.n;
    if (xc >= plate_x0 && xc <= plate_x1) r.plate_sum += syy, ++r.plate_n;
  }
  io::CsvWriter f(path, "depth_m,syy_mean_kpa,syy_min_kpa,syy_under_plate_kpa");
  for (const auto& [d, r] : rows)
    f << static_cast<double>(d) * 1e-4 << r.sum / r.n / 1e3 << r.min / 1e3 << (r.plate_n ? r.plate_sum / r.plate_n / 1e3 : 0.0), f.end_row();
}

// The cycle a break at time t (from the start of cycling) belongs to.
// (A break in the step that ends cycle N, at t = N / f up to round-off, is in cycle N.)
std::int64_t break_cycle(double t, double frequency) {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(t * frequency - 1e-6)));
}

// Broken-bond marks, coloured by when they broke (the paper's Fig. 5 snapshots: 100, 500,
// 1,000, 2,000, 5,000, 10,000 cycles).
const char* break_colour(std::int64_t cycle) {
  if (cycle <= 100) return "#d62728";   // red: the first 100 cycles
  if (cycle <= 1000) return "#ff7f0e";  // orange
  if (cycle <= 5000) return "#1f77b4";  // blue
  return "#7b3294";                     // purple
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

SimSummary run_sim(const TrackConfig& c_in, const SimOptions& o) {
  namespace fs = std::filesystem;
  TrackConfig c = c_in;
  if (o.cycles > 0) c.cycles = o.cycles;
  const auto t_start = std::chrono::steady_clock::now();
  fs::create_directories(o.out_dir);
  SimSummary sum;
  sum.run_id = c.run_id.empty() ? fs::path(o.out_dir).lexically_normal().filename().string() : c.run_id;
  if (sum.run_id.empty() || sum.run_id == "." || sum.run_id == "..") sum.run_id = "run";
  sum.db_path = o.db_path.empty() ? o.out_dir + "/results.sqlite" : o.db_path;
  auto log = [&](const std::string& s) {
    if (o.progress) std::fprintf(stderr, "sim: %s\n", s.c_str());
  };

  TpsaModel m(c, o.threads);
  dem::World& w = m.world();
  log("stage preparation: sample " + c.sample + " (" + std::to_string(w.discs.size()) + " discs, " +
      std::to_string(w.bonds.size()) + " bonds, " + std::to_string(w.clumps.size()) + " clumps)");
  log("stage placement: box " + io::format_number(m.width()) + " m on " + std::to_string(m.fe().elements()) +
      " FE elements (" + io::format_number(c.subgrade_depth) + " m deep), plate " + io::format_number(m.plate_width()) + " m");
  log("numerics: dt = " + io::format_number(m.dt()) + " s (" + std::to_string(c.steps_per_cycle) + " steps per cycle at " +
      io::format_number(c.frequency) + " Hz), DEM mass scale " + io::format_number(m.mass_scale()) + ", FE subcycles " +
      std::to_string(m.fe_subcycles()) + ", skin " + io::format_number(w.skin()) + " m (adaptive to " +
      io::format_number(c.adaptive_skin) + " skins), local damping " + io::format_number(c.local_damping) + " (settling " +
      io::format_number(c.settle_damping) + "), FE damping " + io::format_number(c.fe_damping) + ", " +
      std::to_string(w.threads()) + " thread(s)");
  const std::string haversine = "haversine " + io::format_number(c.stress_min / 1e3) + "-" + io::format_number(c.stress_max / 1e3) +
                                " kPa at " + io::format_number(c.frequency) + " Hz";
  log(c.actuator == "force" ? "load: a force-driven plate of " + io::format_number(c.plate_mass) + " kg/m, " + haversine + " times its width"
                            : "load: the plate a stress servo (gain " + io::format_number(c.servo_gain) + ") following the " + haversine);

  // The results database: the run's row first (a finished run of that id is not overwritten).
  results::ResultsDb db = results::ResultsDb::open(sum.db_path);
  if (auto prior = db.find_run(sum.run_id); prior && !o.checkpoint.resume && prior->status == "finished")
    throw io::InputError(sum.db_path + ": run \"" + sum.run_id + "\" is already finished there; give another --out or run_id");
  results::RunRecord rec;
  rec.run_id = sum.run_id;
  rec.deviator_kpa = (c.stress_max - c.confinement) / 1e3;  // the deviator at the peak, q = sigma_1 - sigma_3
  rec.confining_kpa = c.confinement / 1e3;
  rec.frequency_hz = c.frequency;
  rec.min_stress_kpa = c.stress_min / 1e3;
  rec.cycles_planned = c.cycles;
  rec.status = "running";
  rec.config_toml = read_file(c.file);
  rec.config_fingerprint = o.checkpoint.fingerprint;
  rec.code_version = TRACKSETTLE_VERSION;
  rec.campaign = c.campaign;
  rec.sample_seed = c.sample_seed;
  rec.ballast_height_m = c.ballast_height;
  rec.plate_width_m = m.plate_width();
  rec.box_width_m = m.width();
  rec.settings_json = settings_json(c, m);
  rec.started_utc = results::utc_now();

  const std::int64_t spc = c.steps_per_cycle;
  const std::int64_t cyclic_steps = c.cycles * spc;
  CycleAccum acc;
  run::Options ro;
  ro.dir = o.out_dir;
  ro.magic = kMagic;
  ro.checkpoint = o.checkpoint;
  ro.checkpoint_every = (o.checkpoint_every_cycles > 0 ? o.checkpoint_every_cycles : 100) * spc;
  ro.save = [&](std::ostream& out) {
    m.save(out);
    io::BinaryWriter b{out};
    b.pod(acc);
    b.vec(std::vector<char>(sum.failure.begin(), sum.failure.end()));  // a failed run stays failed on --resume
  };
  ro.load = [&](std::istream& in) {
    m.load(in);
    io::BinaryReader b{in};
    b.pod(acc);
    std::vector<char> failure;
    b.vec(failure);
    sum.failure.assign(failure.begin(), failure.end());
  };
  run::Runner runner(ro);
  const bool resumed = runner.restore();
  if (!resumed || !db.find_run(sum.run_id)) db.put_run(rec);
  else db.set_status(sum.run_id, "running", acc.cycle, 0.0);

  // Outputs. A resume drops what was written after the checkpoint's cycle.
  const std::string cycles_header =
      "cycle,time_s,settlement_mm,ballast_compression_mm,axial_strain_pct,subgrade_settlement_mm,broken_bonds,"
      "broken_bond_fraction,peak_contact_force_n,mean_contact_force_n,plate_stress_max_kpa,plate_stress_min_kpa,"
      "input_work_j,dem_energy_residual_rel,coupled_energy_residual_rel,box_width_mm,side_stress_kpa,lost_discs";
  const std::string hyst_header = "cycle,sample,time_s,plate_stress_kpa,axial_strain_pct";
  // Every term of both ledgers at each cycle's end (J/m, accumulated from t = 0 for the DEM, from
  // the start of cycling for the FE), and the coupled balance.
  const std::string energy_header =
      "cycle,dem_kinetic,dem_strain,dem_bond_strain,dem_friction,dem_rolling,dem_viscous,dem_local_damping,dem_bond_break,"
      "dem_gravity_work,dem_boundary_work,interface_work_on_discs,fe_kinetic,fe_strain,fe_plastic,fe_dashpot,fe_local_damping,"
      "fe_gravity_work,fe_external_work,fe_reaction_work,coupled_balance,dem_mass_change,dem_lost";
  // The files of a snapshot taken at the peak load of cycle n (the paper's Fig. 4).
  auto peak_snapshot = [](std::int64_t n) {
    char fn[64], sn[64], pn[64];
    std::snprintf(fn, sizeof fn, "snapshots/forces_%07lld.svg", static_cast<long long>(n));
    std::snprintf(sn, sizeof sn, "snapshots/fe_syy_%07lld.svg", static_cast<long long>(n));
    std::snprintf(pn, sizeof pn, "snapshots/fe_syy_profile_%07lld.csv", static_cast<long long>(n));
    return std::array<results::SnapshotRecord, 3>{
        {{n, "forces_svg", fn}, {n, "fe_syy_svg", sn}, {n, "fe_syy_profile_csv", pn}}};
  };
  auto is_snapshot = [&](std::int64_t n) { return std::binary_search(c.snapshots.begin(), c.snapshots.end(), n) || n == c.cycles; };
  if (resumed) {
    io::CsvWriter::truncate_after(o.out_dir + "/cycles.csv", static_cast<double>(acc.cycle));
    io::CsvWriter::truncate_after(o.out_dir + "/energy.csv", static_cast<double>(acc.cycle));
    // Hysteresis rows are written within a cycle: cut at the checkpoint's time (column 2), which
    // is measured from the start of cycling.
    io::CsvWriter::truncate_after(o.out_dir + "/hysteresis.csv", w.time() - m.ref.time, 2);
    db.truncate_after(sum.run_id, acc.cycle, w.time() - m.ref.time);
    // A checkpoint past the peak of the cycle in progress keeps that peak's snapshot (taken
    // before it; the database rows of cycles after the checkpoint's were just cut).
    const run::Position at = runner.position();
    if (at.stage == 1 && at.in_stage % spc >= spc / 2 && is_snapshot(acc.cycle + 1))
      for (const results::SnapshotRecord& r : peak_snapshot(acc.cycle + 1))
        if (fs::exists(o.out_dir + "/" + r.path)) db.put_snapshot(sum.run_id, r);
  } else {
    fs::remove(o.out_dir + "/cycles.csv");
    fs::remove(o.out_dir + "/energy.csv");
    fs::remove(o.out_dir + "/hysteresis.csv");
    db.truncate_after(sum.run_id, -1);
  }
  io::CsvWriter cyc(o.out_dir + "/cycles.csv", cycles_header, io::CsvWriter::Append{});
  io::CsvWriter hyst(o.out_dir + "/hysteresis.csv", hyst_header, io::CsvWriter::Append{});
  io::CsvWriter energy(o.out_dir + "/energy.csv", energy_header, io::CsvWriter::Append{});
  auto energy_row = [&](std::int64_t cycle) {
    const dem::EnergyLedger e = w.energy();
    const fem::EnergyLedger f = m.fe().energy();
    energy << cycle << e.kinetic << e.strain << e.bond_strain << e.friction << e.rolling << e.viscous << e.local_damping
           << e.bond_break << e.gravity_work << e.boundary_work << m.interface().work_on_discs() << f.kinetic << f.strain
           << f.plastic << f.dashpot << f.local_damping << f.gravity_work << f.external_work << f.reaction_work
           << m.coupled_energy().balance << e.mass_change << e.lost;
    energy.end_row();
  };
  // ParaView frames of the DEM only: this run's CSVs are its own (cycles, energy, hysteresis).
  dem::OutputWriter snap(o.out_dir + "/dem", c.vtk, w.bonds.size() > 0, false, {}, resumed ? w.step_index() : -1, w.time(),
                         /*events_written=*/0, /*clumps=*/false, /*csv=*/false);
  io::PvdSeries fe_pvd(o.out_dir + "/fem/fem.pvd");
  if (c.vtk) {
    fs::create_directories(o.out_dir + "/fem");
    if (resumed) fe_pvd.restore(w.time());
  }
  // Hysteresis samples go to the database once a cycle (and before every checkpoint, which takes
  // them as written), not in a transaction of their own per sample.
  std::vector<results::HysteresisSample> hbuf;
  hbuf.reserve(static_cast<std::size_t>(c.hysteresis_samples) + 2);
  auto flush_hysteresis = [&] {
    db.put_hysteresis(sum.run_id, hbuf);
    hbuf.clear();
  };
  runner.options().before_checkpoint = [&] {
    flush_hysteresis();
    cyc.flush();
    hyst.flush();
    energy.flush();
    snap.flush();
  };

  auto axial_strain = [&] { return m.ref.ballast_height > 0.0 ? (m.plate_settlement() - m.subgrade_settlement()) / m.ref.ballast_height : 0.0; };
  // Bonds broken since cycling began, and how many of them under the plate (the paper: "within
  // the first 100 cycles the majority of the bond breakage happens below the loading plate").
  struct BreakCounts {
    std::int64_t total = 0, under_plate = 0, first_100 = 0, first_100_under_plate = 0;
    std::int64_t thirds[3] = {0, 0, 0};  // by height in the ballast: top, middle, bottom third
  };
  auto count_breaks = [&] {
    BreakCounts b;
    const double x0 = m.plate_x0(), x1 = x0 + m.plate_width();
    for (const dem::BondEvent& ev : w.bond_events) {
      if (ev.time < m.ref.time) continue;
      const bool under = ev.x >= x0 && ev.x <= x1, early = break_cycle(ev.time - m.ref.time, c.frequency) <= 100;
      ++b.total;
      b.under_plate += under;
      b.first_100 += early;
      b.first_100_under_plate += early && under;
      const double h = m.ref.ballast_height > 0.0 ? ev.y / m.ref.ballast_height : 0.0;  // the FE surface at y = 0
      ++b.thirds[h >= 2.0 / 3.0 ? 0 : h >= 1.0 / 3.0 ? 1 : 2];
    }
    return b;
  };
  auto stage_record = [&](std::int64_t index, const std::string& name, std::int64_t steps, const std::string& note) {
    results::StageRecord s;
    s.stage = index;
    s.name = name;
    s.steps = steps;
    s.sim_time_s = w.time();
    s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    s.note = note;
    db.put_stage(sum.run_id, s);
  };
  // A grain that left the box (dem::Domain): warned at the step it goes, before a checkpoint can
  // hold it, even with --quiet (a resume: those lost before its checkpoint were warned by the run
  // that wrote it). Its cycle: 0 before cycling began.
  auto lost_cycle = [&](const dem::LostDisc& l) -> std::int64_t {
    return m.ref.time > 0.0 && l.time >= m.ref.time ? break_cycle(l.time - m.ref.time, c.frequency) : 0;
  };
  std::size_t lost_reported = w.lost.size();
  auto report_lost = [&] {
    for (; lost_reported < w.lost.size(); ++lost_reported) {
      const dem::LostDisc& l = w.lost[lost_reported];
      std::fprintf(stderr,
                   "sim: warning: disc %lld (grain %lld, radius %.3g mm, %lld intact bonds) left the box at (%.3f, %.3f) m in cycle %lld "
                   "and was retired (%.3g J/m of kinetic and stored energy booked as lost)\n",
                   static_cast<long long>(l.id), static_cast<long long>(l.grain), 1e3 * l.radius, static_cast<long long>(l.bonds), l.x, l.y,
                   static_cast<long long>(lost_cycle(l)), l.energy);
    }
  };
  // Settling: until the discs are at rest and the servos hold their targets.
  {
    run::Stage s;
    s.name = "settle";
    s.steps = c.settle_max_steps;
    s.begin = [&] { m.settle_settings(c); };
    s.resume = s.begin;
    s.step = [&] { w.step(); };
    s.observe = [&](std::int64_t, bool) { report_lost(); };
    s.done = [&](std::int64_t k) {
      if (k % 200 != 0 || w.time() < 0.02) return false;
      bool held = m.rms_speed() < c.settle_speed;
      for (const dem::Servo& sv : w.servos) held = held && std::fabs(sv.measured - sv.target) < 0.05 * sv.target;
      return held;
    };
    s.end = [&] {
      const std::int64_t k = runner.position().in_stage;
      m.fe().activate_dashpots();  // the sides' shear dashpots from here on
      m.take_reference();
      acc = CycleAccum{};
      char note[256];
      std::snprintf(note, sizeof note, "rms speed %.3g m/s, plate %.4g kPa, sides %.4g / %.4g kPa, ballast height %.4f m%s",
                    m.rms_speed(), m.plate_stress() / 1e3, w.servos[1].measured / 1e3, w.servos[2].measured / 1e3,
                    m.ref.ballast_height, k >= c.settle_max_steps ? " (stopped at settle_max_steps: not at rest)" : "");
      log(std::string("stage settle: ") + std::to_string(k) + " steps, " + note);
      stage_record(0, "settle", k, note);
      results::CycleRecord r0;  // cycle 0: the state cycling starts from
      r0.time_s = w.time();
      db.put_cycles(sum.run_id, {r0});
      cyc << std::int64_t{0} << w.time() << 0.0 << 0.0 << 0.0 << 0.0 << std::int64_t{0} << 0.0 << 0.0 << 0.0 << m.plate_stress() / 1e3
          << m.plate_stress() / 1e3 << 0.0 << 0.0 << 0.0 << 1e3 * m.box_width()
          << 0.5 * (w.servos[1].measured + w.servos[2].measured) / 1e3 << static_cast<std::int64_t>(w.lost.size());
      cyc.end_row();
      energy_row(0);
    };
    runner.add(std::move(s));
  }
  const auto t_cyclic = std::chrono::steady_clock::now();
  double output_s = 0.0;  // per-cycle records, snapshots, progress (this process)
  auto last_print = t_cyclic;
  std::int64_t cycles_at_start = -1;
  {
    run::Stage s;
    s.name = "cyclic";
    s.steps = cyclic_steps;
    s.begin = [&] { m.cyclic_settings(c); };
    s.resume = s.begin;
    s.step = [&] { w.step(); };
    // The ballast has failed: the run ends at this cycle, status "failed" (TRACK.toml [load]
    // failure_spread, failure_strain).
    s.done = [&](std::int64_t k) {
      if (k % spc != 0) return false;
      const double spread = m.box_width() / m.ref.box_width - 1.0, strain = axial_strain();
      char why[256];
      if (spread > c.failure_spread)
        std::snprintf(why, sizeof why, "the ballast spread sideways: the box is %.1f %% wider than at the start (load.failure_spread %.3g)",
                      100.0 * spread, c.failure_spread);
      else if (strain > c.failure_strain)
        std::snprintf(why, sizeof why, "the axial strain reached %.1f %% (load.failure_strain %.3g)", 100.0 * strain, c.failure_strain);
      else if (const TpsaModel::ElementArea a = c.failure_element_area > 0.0 ? m.min_element_area() : TpsaModel::ElementArea{};
               a.ratio < c.failure_element_area)
        std::snprintf(why, sizeof why,
                      "the subgrade has flowed: the FE element at (%.3f, %.3f) m is down to %.2f of its area (load.failure_element_area %.3g)",
                      a.x, a.y, a.ratio, c.failure_element_area);
      else
        return false;
      sum.failure = std::string(why) + " at cycle " + std::to_string(k / spc);
      return true;
    };
    s.observe = [&](std::int64_t k, bool) {
      report_lost();
      if (cycles_at_start < 0) cycles_at_start = acc.cycle;
      const double sp = m.plate_stress();
      acc.stress_max = std::max(acc.stress_max, sp);
      acc.stress_min = std::min(acc.stress_min, sp);
      acc.side_stress_sum += w.servos[1].measured + w.servos[2].measured;
      const std::int64_t cycle_now = (k - 1) / spc + 1;  // the cycle this step belongs to
      const std::int64_t in_cycle = (k - 1) % spc + 1;
      if (std::binary_search(c.hysteresis.begin(), c.hysteresis.end(), cycle_now) &&
          in_cycle % std::max<std::int64_t>(1, spc / c.hysteresis_samples) == 0) {
        results::HysteresisSample h;
        h.cycle = cycle_now;
        h.sample = in_cycle / std::max<std::int64_t>(1, spc / c.hysteresis_samples);
        h.time_s = w.time() - m.ref.time;
        h.plate_stress_kpa = sp / 1e3;
        h.axial_strain_pct = 100.0 * axial_strain();
        hyst << h.cycle << h.sample << h.time_s << h.plate_stress_kpa << h.axial_strain_pct;
        hyst.end_row();
        hbuf.push_back(h);
      }
      // The paper's Fig. 4 at the peak load of a snapshot cycle: the force chains over sigma_yy in
      // the FE zone, in one picture (and the FE map alone).
      if (in_cycle == spc / 2 && is_snapshot(cycle_now)) {
        const io::ScopedTimer timer(output_s);
        fs::create_directories(o.out_dir + "/snapshots");
        const auto files = peak_snapshot(cycle_now);
        dem::PictureOptions po;
        po.forces = true;
        po.faint_discs = true;
        po.underlay = fe_underlay(m.fe(), c.stress_max);
        char sub[200];
        std::snprintf(sub, sizeof sub, "plate stress %.0f kPa; FE zone: sigma_yy from 0 (white) to -%.0f kPa or less (dark blue)",
                      sp / 1e3, c.stress_max / 1e3);
        po.title = sum.run_id + ", N = " + std::to_string(cycle_now) + " at the peak load: contact forces (width proportional to the normal force)";
        po.subtitle = sub;
        dem::write_picture(o.out_dir + "/" + files[0].path, w, po);
        write_fe_syy_svg(o.out_dir + "/" + files[1].path, m.fe(), sum.run_id + ", N = " + std::to_string(cycle_now) + " at the peak load");
        write_fe_syy_profile(o.out_dir + "/" + files[2].path, m.fe(), m.plate_x0(), m.plate_x0() + m.plate_width());
        for (const results::SnapshotRecord& r : files) db.put_snapshot(sum.run_id, r);
      }
      if (k % spc != 0) return;
      flush_hysteresis();
      const io::ScopedTimer timer(output_s);
      acc.cycle = k / spc;
      results::CycleRecord r;
      r.cycle = acc.cycle;
      r.time_s = w.time();
      r.settlement_mm = 1e3 * m.plate_settlement();
      r.subgrade_settlement_mm = 1e3 * m.subgrade_settlement();
      r.ballast_compression_mm = r.settlement_mm - r.subgrade_settlement_mm;
      r.axial_strain_pct = 100.0 * axial_strain();
      // Bonds retired with a lost disc were intact and did not break.
      r.broken_bonds = m.ref.bonds_intact - static_cast<std::int64_t>(w.bonds.intact()) -
                       (static_cast<std::int64_t>(w.bonds.count(dem::BondBreak::Lost)) - m.ref.bonds_lost);
      r.broken_bond_fraction = m.ref.bonds_intact > 0 ? static_cast<double>(r.broken_bonds) / static_cast<double>(m.ref.bonds_intact) : 0.0;
      double peak = 0.0, total = 0.0;
      std::size_t n = 0;
      for (const dem::ContactView& cv : w.contacts()) {
        if (cv.wall) continue;
        const double f = std::hypot(cv.fx, cv.fy);
        peak = std::max(peak, f);
        total += f;
        ++n;
      }
      r.peak_contact_force_n = peak;
      r.mean_contact_force_n = n ? total / static_cast<double>(n) : 0.0;
      r.plate_stress_max_kpa = acc.stress_max / 1e3;
      r.plate_stress_min_kpa = acc.stress_min / 1e3;
      const dem::EnergyLedger e = w.energy();
      const TpsaModel::CoupledEnergy ce = m.coupled_energy();
      r.input_work_j = ce.input;
      r.energy_residual_rel = e.balance() / e.scale();
      r.coupled_energy_residual_rel = std::fabs(ce.input) > 0.0 ? (ce.balance - m.ref.coupled_balance) / std::fabs(ce.input) : 0.0;
      r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      db.put_cycles(sum.run_id, {r});
      cyc << r.cycle << r.time_s << r.settlement_mm << r.ballast_compression_mm << r.axial_strain_pct << r.subgrade_settlement_mm
          << r.broken_bonds << r.broken_bond_fraction << r.peak_contact_force_n << r.mean_contact_force_n << r.plate_stress_max_kpa
          << r.plate_stress_min_kpa << r.input_work_j << r.energy_residual_rel << r.coupled_energy_residual_rel << 1e3 * m.box_width()
          << acc.side_stress_sum / (2.0 * static_cast<double>(spc)) / 1e3 << static_cast<std::int64_t>(w.lost.size());
      cyc.end_row();

      energy_row(r.cycle);
      acc.stress_max = -1e300;
      acc.stress_min = 1e300;
      acc.side_stress_sum = 0.0;
      sum.cycles_done = acc.cycle;
      sum.settlement_mm = r.settlement_mm;
      sum.axial_strain_pct = r.axial_strain_pct;
      sum.broken_bond_fraction = r.broken_bond_fraction;
      if (is_snapshot(acc.cycle) || !sum.failure.empty()) {
        snap.write_vtk(w);
        if (c.vtk) {
          char name[64];
          std::snprintf(name, sizeof name, "fem_%07lld.vtu", static_cast<long long>(acc.cycle));
          fem::write_vtu(o.out_dir + "/fem/" + name, m.fe());
          fe_pvd.add(w.time(), name);
          db.put_snapshot(sum.run_id, {acc.cycle, "dem_vtp", "dem/vtk/discs.pvd"});
          db.put_snapshot(sum.run_id, {acc.cycle, "fem_vtu", std::string("fem/") + name});
        }
        // The paper's Fig. 5: where the bonds broken since cycling began are, coloured by when.
        fs::create_directories(o.out_dir + "/snapshots");
        char bn[64];
        std::snprintf(bn, sizeof bn, "snapshots/bonds_%07lld.svg", static_cast<long long>(acc.cycle));
        const BreakCounts bc = count_breaks();
        dem::PictureOptions po;
        po.faint_discs = true;
        po.mark_px = 3.5;
        for (const dem::BondEvent& ev : w.bond_events)
          if (ev.time >= m.ref.time) po.marks.push_back({{ev.x, ev.y}, break_colour(break_cycle(ev.time - m.ref.time, c.frequency))});
        char sub[320];
        std::snprintf(sub, sizeof sub,
                      "%lld broken, %lld under the plate; top / middle / bottom third of the layer %lld / %lld / %lld; red: cycles 1-100, "
                      "orange 101-1,000, blue 1,001-5,000, purple later",
                      static_cast<long long>(bc.total), static_cast<long long>(bc.under_plate), static_cast<long long>(bc.thirds[0]),
                      static_cast<long long>(bc.thirds[1]), static_cast<long long>(bc.thirds[2]));
        po.title = sum.run_id + ", N = " + std::to_string(acc.cycle) + ": broken bonds";
        po.subtitle = sub;
        dem::write_picture(o.out_dir + "/" + bn, w, po);
        db.put_snapshot(sum.run_id, {acc.cycle, "bonds_svg", bn});
      }
      const auto now = std::chrono::steady_clock::now();
      if (o.progress && (std::chrono::duration<double>(now - last_print).count() > 2.0 || acc.cycle == c.cycles)) {
        last_print = now;
        const double el = std::chrono::duration<double>(now - t_cyclic).count();
        const double rate = el > 0 ? static_cast<double>(acc.cycle - cycles_at_start) / el : 0.0;
        std::fprintf(stderr, "sim: cyclic %lld/%lld cycles, %.3g cycles/s, ETA %.0f s, settlement %.3f mm, axial strain %.3f %%, broken bonds %.3g %%\n",
                     static_cast<long long>(acc.cycle), static_cast<long long>(c.cycles), rate,
                     rate > 0 ? static_cast<double>(c.cycles - acc.cycle) / rate : 0.0, r.settlement_mm, r.axial_strain_pct,
                     100.0 * r.broken_bond_fraction);
      }
    };
    s.end = [&] {
      stage_record(1, "cyclic", runner.position().in_stage,
                   std::to_string(acc.cycle) + " cycles" + (sum.failure.empty() ? std::string() : "; failed: " + sum.failure));
      if (!sum.failure.empty()) log("stage cyclic: the ballast failed: " + sum.failure);
    };
    runner.add(std::move(s));
  }
  // (Named here: the checkpoint holds the stage's index, and the stages are listed only now.)
  if (resumed) log("resuming in stage " + runner.stage_name() + " at cycle " + std::to_string(acc.cycle));
  run::Result rr;
  try {
    rr = runner.run();
  } catch (const std::exception& e) {
    // A blow-up or a write failure: the rows so far stay, and the run says why it ended.
    flush_hysteresis();
    cyc.flush();
    hyst.flush();
    energy.flush();
    db.set_status(sum.run_id, "error", acc.cycle, std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(),
                  e.what());
    throw;
  }
  flush_hysteresis();
  cyc.flush();
  hyst.flush();
  energy.flush();
  snap.flush();
  sum.finished = rr.finished;
  sum.cycles_done = acc.cycle;
  sum.dt = m.dt();
  sum.mass_scale = m.mass_scale();
  sum.fe_subcycles = m.fe_subcycles();
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  db.set_status(sum.run_id, !sum.failure.empty() ? "failed" : rr.finished ? "finished" : "stopped", acc.cycle, sum.wall_s, sum.failure);

  // Plots of what is stored: settlement and axial strain vs N (linear and log), broken bonds.
  const std::vector<results::CycleRecord> rows = db.read_cycles(sum.run_id);
  std::vector<double> n, s_mm, eps, brk;
  for (const auto& r : rows) {
    if (r.cycle < 1) continue;
    n.push_back(static_cast<double>(r.cycle));
    s_mm.push_back(r.settlement_mm);
    eps.push_back(r.axial_strain_pct);
    brk.push_back(100.0 * r.broken_bond_fraction);
  }
  if (!n.empty()) {
    for (bool log_x : {false, true}) {
      io::SvgPlot p("Plate settlement and ballast axial strain (" + sum.run_id + ")", "load cycles N", "settlement (mm) / strain (%)", log_x);
      p.line(n, s_mm, io::SvgPlot::palette(0), "plate settlement (mm)");
      p.line(n, eps, io::SvgPlot::palette(1), "ballast axial strain (%)");
      p.write(o.out_dir + (log_x ? "/settlement_log.svg" : "/settlement.svg"));
    }
    io::SvgPlot b("Broken bonds (" + sum.run_id + ")", "load cycles N", "broken bonds (% of initial)", true);
    b.line(n, brk, io::SvgPlot::palette(2), "broken bonds");
    b.write(o.out_dir + "/breakage.svg");
  }
  // Hysteresis loops (the paper's Fig. 3): plate stress against ballast axial strain through the
  // recorded cycles, from hysteresis.csv.
  {
    std::ifstream in(o.out_dir + "/hysteresis.csv");
    std::string line;
    std::getline(in, line);
    std::map<std::int64_t, std::pair<std::vector<double>, std::vector<double>>> loops;
    while (std::getline(in, line)) {
      std::istringstream f(line);
      std::string cell;
      std::vector<double> v;
      while (std::getline(f, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
      if (v.size() != 5) continue;
      loops[static_cast<std::int64_t>(v[0])].first.push_back(v[4]);
      loops[static_cast<std::int64_t>(v[0])].second.push_back(v[3]);
    }
    if (!loops.empty()) {
      io::SvgPlot p("Plate stress vs ballast axial strain (" + sum.run_id + ")", "axial strain (%)", "plate stress (kPa)", false);
      std::size_t k = 0;
      for (const auto& [cycle, xy] : loops) p.line(xy.first, xy.second, io::SvgPlot::palette(k++), "N = " + std::to_string(cycle));
      p.write(o.out_dir + "/hysteresis.svg");
    }
  }
  const BreakCounts bc_end = count_breaks();
  std::ofstream j(o.out_dir + "/run.json");
  j.precision(10);
  j << "{\n  \"run_id\": \"" << sum.run_id << "\",\n  \"finished\": " << (sum.finished ? "true" : "false")
    << ",\n  \"status\": \"" << (!sum.failure.empty() ? "failed" : sum.finished ? "finished" : "stopped") << "\",\n  \"failure\": \""
    << sum.failure << "\",\n  \"cycles\": " << sum.cycles_done << ",\n  \"cycles_planned\": " << c.cycles << ",\n  \"settlement_mm\": " << sum.settlement_mm
    << ",\n  \"axial_strain_pct\": " << sum.axial_strain_pct << ",\n  \"broken_bond_fraction\": " << sum.broken_bond_fraction
    << ",\n  \"resumed_from_step\": " << rr.resumed_from << ",\n  \"wall_s\": " << sum.wall_s << ",\n  \"settings\": "
    << settings_json(c, m) << ",\n  \"interface_work_walls_j\": " << m.interface().work_walls()
    << ",\n  \"interface_work_nodes_j\": " << m.interface().work_nodes() << ",\n  \"bond_breaks\": {\"total\": " << bc_end.total
    << ", \"under_plate\": " << bc_end.under_plate << ", \"first_100_cycles\": " << bc_end.first_100
    << ", \"first_100_cycles_under_plate\": " << bc_end.first_100_under_plate << ", \"top_third\": " << bc_end.thirds[0]
    << ", \"middle_third\": " << bc_end.thirds[1] << ", \"bottom_third\": " << bc_end.thirds[2] << "}" << ",\n  \"profile_s\": {\"stepping\": " << rr.seconds
    << ", \"fe_and_coupling\": " << m.interface().seconds() << ", \"cycle_records_and_snapshots\": " << output_s
    << ", \"dem\": " << rr.seconds - m.interface().seconds() - output_s << ", \"dem_pairs\": " << w.profile.pairs
    << ", \"dem_walls\": " << w.profile.walls << ", \"dem_bonds\": " << w.profile.bonds << ", \"dem_reduce\": " << w.profile.reduce
    << ", \"dem_integrate\": " << w.profile.integrate << ", \"dem_rebuild\": " << w.profile.rebuild << ", \"dem_finish\": " << w.profile.finish
    << ", \"fixes_servos_and_interface\": " << w.profile.fixes << ", \"steps_timed\": " << w.profile.steps
    << ", \"neighbour_rebuilds\": " << w.rebuilds() << "}" << ",\n  \"lost_discs\": [";
  for (std::size_t k = 0; k < w.lost.size(); ++k) {
    const dem::LostDisc& l = w.lost[k];
    j << (k ? ", " : "") << "{\"id\": " << l.id << ", \"grain\": " << l.grain << ", \"radius_mm\": " << 1e3 * l.radius
      << ", \"cycle\": " << lost_cycle(l) << ", \"x_m\": " << l.x
      << ", \"y_m\": " << l.y << ", \"energy_j\": " << l.energy << ", \"bonds\": " << l.bonds << "}";
  }
  j << "]"
    << ",\n  \"database\": \"" << sum.db_path << "\"\n}\n";
  if (o.progress) {
    std::fprintf(stderr, "sim: profile of this run: %.3g s stepping = DEM %.3g s + FE and coupling %.3g s + cycle records %.3g s\n", rr.seconds,
                 rr.seconds - m.interface().seconds() - output_s, m.interface().seconds(), output_s);
    const dem::StepProfile& p = w.profile;
    const double tot = std::max(1e-12, p.total());
    std::fprintf(stderr,
                 "sim: per step (thread 0): pairs %.0f %%, walls %.0f %%, bonds %.0f %%, force sums %.0f %%, integration %.0f %%, "
                 "neighbour lists %.0f %% (%lld rebuilds in %lld steps), breaks and totals %.0f %%, fixes (servos, FE and coupling) %.0f %%\n",
                 100 * p.pairs / tot, 100 * p.walls / tot, 100 * p.bonds / tot, 100 * p.reduce / tot, 100 * p.integrate / tot,
                 100 * p.rebuild / tot, static_cast<long long>(w.rebuilds()), static_cast<long long>(w.step_index()), 100 * p.finish / tot,
                 100 * p.fixes / tot);
  }
  return sum;
}

}  // namespace ts::sim
