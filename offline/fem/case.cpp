#include "fem/case.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "common/checkpoint.hpp"
#include "common/csv.hpp"
#include "common/input.hpp"
#include "common/stage_runner.hpp"
#include "common/vtk.hpp"

namespace ts::fem {
namespace {

// Words in the order of the enum's values.
EdgeBc edge_bc(const io::Table& t, const char* key, EdgeBc fallback) {
  return static_cast<EdgeBc>(
      t.choice(key, {"free", "roller", "fixed", "viscous", "roller_viscous"}, static_cast<std::size_t>(fallback)));
}

}  // namespace

Case load_case(const std::string& file) {
  const toml::table root = io::parse_toml_file(file);
  io::Table top(root, "", file);
  Case c;
  c.file = file;
  if (auto m = top.table("mesh")) {
    c.width = m->number_or("width", c.width);
    c.height = m->number_or("height", c.height);
    c.nx = static_cast<int>(m->integer_or("nx", c.nx));
    c.ny = static_cast<int>(m->integer_or("ny", c.ny));
    c.grading = m->number_or("grading", c.grading);
    c.x_grading = m->number_or("x_grading", c.x_grading);
    if (!(c.width > 0.0)) m->fail("width", "must be > 0");
    if (!(c.height > 0.0)) m->fail("height", "must be > 0");
    if (c.nx < 1 || c.nx > 4000) m->fail("nx", "must be in [1, 4000]");
    if (c.ny < 1 || c.ny > 4000) m->fail("ny", "must be in [1, 4000]");
    if (static_cast<long long>(c.nx) * c.ny > 2000000) m->fail("ny", "nx x ny must be at most 2,000,000 elements");
    if (!(c.grading > 0.01 && c.grading <= 100.0)) m->fail("grading", "must be in (0.01, 100]");
    if (!(c.x_grading > 0.01 && c.x_grading <= 100.0)) m->fail("x_grading", "must be in (0.01, 100]");
    m->finish();
  }
  if (auto m = top.table("material")) {
    c.material.model = static_cast<Material::Model>(m->choice("model", {"elastic", "mohr_coulomb"}, 1));
    Material& a = c.material;
    a.E = m->number_or("E", a.E);
    a.nu = m->number_or("nu", a.nu);
    a.density = m->number_or("density", a.density);
    a.cohesion = m->number_or("cohesion", a.cohesion);
    a.friction_deg = m->number_or("friction_deg", a.friction_deg);
    a.dilation_deg = m->number_or("dilation_deg", a.dilation_deg);
    if (m->has("tension_cutoff")) {
      a.tension_cutoff = m->number("tension_cutoff");
      if (!(a.tension_cutoff >= 0.0)) m->fail("tension_cutoff", "must be >= 0 (leave it out for the Mohr-Coulomb apex)");
    }
    const std::string err = a.check();
    if (!err.empty()) m->fail(err.substr(0, err.find(' ')), err);
    m->finish();
  }
  if (auto b = top.table("boundary")) {
    c.left = edge_bc(*b, "left", c.left);
    c.right = edge_bc(*b, "right", c.right);
    c.bottom = edge_bc(*b, "bottom", c.bottom);
    c.top = edge_bc(*b, "top", c.top);
    b->finish();
  }
  // The enum orders the words of each choice below follow (static_cast from the index).
  static_assert(static_cast<int>(EdgeBc::Viscous) == 3 && static_cast<int>(EdgeBc::RollerViscous) == 4 && static_cast<int>(Material::Model::MohrCoulomb) == 1 &&
                static_cast<int>(Load::Type::Velocity) == 1 && static_cast<int>(Load::Edge::Right) == 3 &&
                static_cast<int>(Load::Time::Haversine) == 2 && static_cast<int>(Load::Time::Table) == 4);
  for (const io::Table& l : top.tables("load")) {
    Load d;
    d.type = static_cast<Load::Type>(l.choice("type", {"pressure", "velocity"}, 0));
    const std::string edge = l.string_or("edge", "top");
    d.edge = static_cast<Load::Edge>(l.choice("edge", {"top", "bottom", "left", "right"}, 0));
    const bool across = d.edge == Load::Edge::Top || d.edge == Load::Edge::Bottom;
    const char* k0 = across ? "x0" : "y0";
    const char* k1 = across ? "x1" : "y1";
    if (l.has(across ? "y0" : "x0") || l.has(across ? "y1" : "x1"))
      l.fail(across ? "y0" : "x0", std::string("a load on the ") + edge + " edge takes " + k0 + " and " + k1);
    const double len = across ? c.width : c.height;
    d.x0 = l.number(k0);
    d.x1 = l.number(k1);
    d.value = l.number("value");
    if (!(d.x1 > d.x0)) l.fail(k1, std::string("must be > ") + k0);
    if (d.x0 < 0.0 || d.x1 > len) l.fail(k1, "the interval must lie on the " + edge + " edge [0, " + (across ? "width" : "height") + "]");
    d.time = static_cast<Load::Time>(
        l.choice("time_function", {"constant", "ramp", "haversine", "pulse", "table"}, l.has("frequency_hz") ? 2 : 1));
    if (d.time == Load::Time::Ramp) {
      d.ramp_time = l.number_or("ramp_time", 0.0);
      if (!(d.ramp_time >= 0.0)) l.fail("ramp_time", "must be >= 0");
    } else if (d.time == Load::Time::Haversine) {
      d.frequency_hz = l.number("frequency_hz");
      d.min_value = l.number_or("min_value", 0.0);
      if (!(d.frequency_hz > 0.0)) l.fail("frequency_hz", "must be > 0");
      d.cycles = l.number_or("cycles", 0.0);
      if (!(d.cycles >= 0.0)) l.fail("cycles", "must be >= 0 (0 = forever)");
    } else if (d.time == Load::Time::Pulse) {
      d.pulse_duration = l.number("pulse_duration");
      if (!(d.pulse_duration > 0.0)) l.fail("pulse_duration", "must be > 0 (s)");
    } else if (d.time == Load::Time::Table) {
      // The factor history: history = [t0, f0, t1, f1, ...] or history_file = "x.csv" (t,f).
      io::read_table(l, "history", "history_file", d.table_t, d.table_f, &d.history_file);
    }
    l.finish();
    c.loads.push_back(d);
  }
  if (auto s = top.table("solver")) {
    c.time = s->number_or("time", 0.0);
    c.steps = s->integer_or("steps", 0);
    if (c.time < 0.0) s->fail("time", "must be >= 0");
    if (c.steps < 0) s->fail("steps", "must be >= 0");
    if (s->has("time") && s->has("steps")) s->fail("steps", "give time or steps, not both");
    c.gravity = s->vec2_or("gravity", c.gravity);
    c.static_damping = s->number_or("static_damping", c.static_damping);
    c.damping = s->number_or("damping", c.damping);
    c.static_ratio = s->number_or("static_ratio", c.static_ratio);
    c.static_max_steps = s->integer_or("static_max_steps", c.static_max_steps);
    c.dt = s->number_or("dt", 0.0);
    c.safety = s->number_or("safety", c.safety);
    c.output_every = s->integer_or("output_every", c.output_every);
    c.vtk = s->boolean_or("vtk", c.vtk);
    if (!(c.static_damping >= 0.0 && c.static_damping < 1.0)) s->fail("static_damping", "must be in [0, 1)");
    if (!(c.damping >= 0.0 && c.damping < 1.0)) s->fail("damping", "must be in [0, 1)");
    if (!(c.static_ratio > 0.0)) s->fail("static_ratio", "must be > 0");
    if (!(c.dt >= 0.0)) s->fail("dt", "must be >= 0 (0 = automatic)");
    if (!(c.safety > 0.0 && c.safety <= 1.0)) s->fail("safety", "must be in (0, 1]");
    if (c.output_every < 1) s->fail("output_every", "must be >= 1");
    s->finish();
  }
  // Monitors last: they check ids against the mesh and default `every` to output_every.
  const std::int64_t n_nodes = static_cast<std::int64_t>(c.nx + 1) * (c.ny + 1);
  const std::int64_t n_elements = static_cast<std::int64_t>(c.nx) * c.ny;
  for (const io::Table& t : top.tables("monitor")) {
    Monitor mo;
    mo.name = t.string_or("name", "monitor" + std::to_string(c.monitors.size() + 1));
    if (t.has("nodes")) mo.nodes = t.integers("nodes");
    if (t.has("elements")) mo.elements = t.integers("elements");
    for (std::int64_t id : mo.nodes)
      if (id < 0 || id >= n_nodes) t.fail("nodes", "node " + std::to_string(id) + " is not in the mesh (0.." + std::to_string(n_nodes - 1) + ")");
    for (std::int64_t id : mo.elements)
      if (id < 0 || id >= n_elements)
        t.fail("elements", "element " + std::to_string(id) + " is not in the mesh (0.." + std::to_string(n_elements - 1) + ")");
    if (t.has("points")) {
      // [x0, y0, x1, y1, ...]: the nearest node of the undeformed mesh to each point.
      const std::vector<double> p = t.numbers("points");
      if (p.empty() || p.size() % 2 != 0) t.fail("points", "expected a flat list [x0, y0, x1, y1, ...] (m)");
      const Mesh mesh = rectangle(c.width, c.height, c.nx, c.ny, c.grading, c.x_grading);
      for (std::size_t k = 0; k < p.size(); k += 2) {
        std::size_t best = 0;
        for (std::size_t i = 1; i < mesh.x.size(); ++i)
          if (std::hypot(mesh.x[i] - p[k], mesh.y[i] - p[k + 1]) < std::hypot(mesh.x[best] - p[k], mesh.y[best] - p[k + 1])) best = i;
        mo.nodes.push_back(static_cast<std::int64_t>(best));
      }
    }
    mo.every = t.integer_or("every", c.output_every);
    if (mo.every < 1) t.fail("every", "must be >= 1 (loading steps)");
    if (mo.nodes.empty() && mo.elements.empty()) t.fail("nodes", "a monitor needs nodes, points or elements");
    t.finish();
    c.monitors.push_back(mo);
  }
  top.finish();
  return c;
}

void write_vtu(const std::string& path, const Model& m) {
  std::ostringstream o;
  const std::size_t n = m.nodes(), ne = m.elements();
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
       "<UnstructuredGrid><Piece NumberOfPoints=\""
    << n << "\" NumberOfCells=\"" << ne << "\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  o.precision(9);
  for (std::size_t i = 0; i < n; ++i) o << m.x(static_cast<int>(i)) << ' ' << m.y(static_cast<int>(i)) << " 0\n";
  o << "</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& e : m.mesh().elements) o << e[0] << ' ' << e[1] << ' ' << e[2] << ' ' << e[3] << '\n';
  o << "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < ne; ++e) o << 4 * (e + 1) << '\n';
  o << "</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < ne; ++e) o << "9\n";
  o << "</DataArray></Cells>\n<PointData>\n<DataArray type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) o << m.ux()[i] << ' ' << m.uy()[i] << " 0\n";
  o << "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) o << m.vx()[i] << ' ' << m.vy()[i] << " 0\n";
  o << "</DataArray>\n</PointData>\n<CellData>\n";
  const char* names[4] = {"sxx", "syy", "sxy", "szz"};
  for (int c = 0; c < 4; ++c) {
    o << "<DataArray type=\"Float64\" Name=\"" << names[c] << "\" format=\"ascii\">\n";
    for (std::size_t e = 0; e < ne; ++e) o << m.element_stress(e)[static_cast<std::size_t>(c)] << '\n';
    o << "</DataArray>\n";
  }
  o << "<DataArray type=\"Float64\" Name=\"plastic_strain\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < ne; ++e) o << m.element_equivalent_plastic_strain(e) << '\n';
  o << "</DataArray>\n</CellData>\n</Piece></UnstructuredGrid></VTKFile>\n";
  std::ofstream f(path);
  if (!f || !(f << o.str())) throw std::runtime_error(path + ": cannot write");
}

namespace {
constexpr char kMagic[9] = "TSFEMCK3";  // the checkpoint of an FE case (common/stage_runner.hpp); 3: stages
}  // namespace

RunReport run_case(const Case& c, const std::string& out, const RunOptions& opt) {
  const bool quiet = opt.quiet;
  namespace fs = std::filesystem;
  fs::create_directories(out);
  if (c.vtk) fs::create_directories(out + "/vtk");
  const auto t0 = std::chrono::steady_clock::now();
  Model m(rectangle(c.width, c.height, c.nx, c.ny, c.grading, c.x_grading), c.material);
  m.set_edges(c.left, c.right, c.bottom, c.top);
  m.set_gravity(c.gravity[0], c.gravity[1]);
  RunReport r;
  r.dt = c.dt > 0.0 ? c.dt : m.stable_dt(c.safety);
  if (c.dt > m.stable_dt(1.0))
    throw io::InputError(c.file + ": solver.dt = " + io::format_number(c.dt) + ": above the stable step " +
                         io::format_number(m.stable_dt(1.0)) + " s of this mesh");
  io::PvdSeries pvd(out + "/vtk/fem.pvd");
  // Frames are named by loading step, so a resumed run lists the earlier ones again.
  auto frame_name = [](std::int64_t step) {
    char name[64];
    std::snprintf(name, sizeof name, "fem_%09lld.vtu", static_cast<long long>(step));
    return std::string(name);
  };
  auto vtk = [&](std::int64_t step, double t) {
    if (!c.vtk) return;
    write_vtu(out + "/vtk/" + frame_name(step), m);
    pvd.add(t, frame_name(step));
  };
  const std::int64_t every_frame = c.output_every * 10;
  const std::int64_t steps = c.steps > 0 ? c.steps : static_cast<std::int64_t>(std::ceil(c.time / r.dt));
  const bool geostatic = c.gravity[0] != 0.0 || c.gravity[1] != 0.0;
  // Stages: geostatic equilibrium under gravity (when there is gravity), then loading. The loads
  // are part of the model from the loading stage on (a checkpoint inside it holds their state).
  run::Options ro;
  ro.dir = out;
  ro.magic = kMagic;
  ro.checkpoint = opt.checkpoint;
  ro.checkpoint_every = opt.checkpoint.every > 0 ? opt.checkpoint.every : every_frame;
  ro.progress = quiet ? "" : "fem";
  ro.progress_total = steps;
  run::Runner runner(ro);
  const std::size_t loading = geostatic ? 1 : 0;
  bool loads_added = false;
  auto add_loads = [&] {
    if (loads_added) return;
    for (const Load& l : c.loads) m.add_load(l);
    loads_added = true;
  };
  // The geostatic stage's outcome goes into the checkpoint with the model.
  auto stage_io = [&](auto& io) {
    io.pod(r.static_steps);
    io.pod(r.static_ratio);
    io.pod(r.static_converged);
  };
  runner.options().save = [&](std::ostream& o) {
    m.save(o);
    io::BinaryWriter w{o};
    stage_io(w);
  };
  runner.options().load = [&](std::istream& in) {
    const run::Position& p = runner.position();
    if (p.stage > static_cast<std::int64_t>(loading) || (p.stage == static_cast<std::int64_t>(loading) && p.begun)) add_loads();
    m.load(in);
    io::BinaryReader rd{in};
    stage_io(rd);
  };
  std::string header = "time_s";
  for (std::size_t k = 0; k < c.loads.size(); ++k) {
    const std::string p = "load" + std::to_string(k);
    header += "," + p + "_force_N_per_m," + p + "_pressure_pa," + p + "_settlement_m";
  }
  std::unique_ptr<io::CsvWriter> ld;
  auto row = [&] {
    *ld << m.time();
    for (std::size_t k = 0; k < m.load_count(); ++k) *ld << m.load_force(k) << m.load_pressure(k) << m.load_settlement(k);
    ld->end_row();
  };
  // Monitors: rows step,time_s,monitor,kind,id,x,y,ux,uy,vx,vy,sxx,syy,sxy,szz,plastic_strain
  // (nodes leave the stress fields empty; elements give their centroid and no motion).
  std::unique_ptr<io::CsvWriter> mon;
  const char* mon_header = "step,time_s,monitor,kind,id,x,y,ux,uy,vx,vy,sxx,syy,sxy,szz,plastic_strain";
  auto monitor_rows = [&](std::int64_t s) {
    if (!mon) return;
    for (const Monitor& mo : c.monitors) {
      if (s % mo.every != 0) continue;
      for (std::int64_t id : mo.nodes) {
        const std::size_t i = static_cast<std::size_t>(id);
        *mon << s << m.time() << mo.name << "node" << id << m.x(static_cast<int>(i)) << m.y(static_cast<int>(i)) << m.ux()[i]
             << m.uy()[i] << m.vx()[i] << m.vy()[i] << "" << "" << "" << "" << "";
        mon->end_row();
      }
      for (std::int64_t id : mo.elements) {
        const std::size_t e = static_cast<std::size_t>(id);
        double cx = 0.0, cy = 0.0;
        for (int nd : m.mesh().elements[e]) {
          cx += 0.25 * m.x(nd);
          cy += 0.25 * m.y(nd);
        }
        const auto st = m.element_stress(e);
        *mon << s << m.time() << mo.name << "element" << id << cx << cy << "" << "" << "" << "" << st[0] << st[1] << st[2]
             << st[3] << m.element_equivalent_plastic_strain(e);
        mon->end_row();
      }
    }
  };
  runner.options().before_checkpoint = [&] {
    if (ld) ld->flush();
    if (mon) mon->flush();
  };
  // The geostatic stage's convergence flag outlives the block that makes the stage: the stage's
  // functions run later, in runner.run() (AddressSanitizer found it in the block's scope).
  bool converged = false;
  if (geostatic) {
    run::Stage g;
    g.name = "geostatic";
    g.steps = c.static_max_steps;
    g.step = [&] { converged = m.static_step(runner.position().in_stage, c.static_damping, c.static_ratio, r.dt); };
    g.done = [&converged](std::int64_t) { return converged; };
    g.end = [&] {
      m.finish_static();
      r.static_steps = runner.position().in_stage;
      r.static_ratio = m.static_ratio();
      r.static_converged = m.static_ratio() < c.static_ratio;
      if (!r.static_converged) {
        std::fprintf(stderr,
                     "fem: warning: geostatic stage stopped at solver.static_max_steps = %lld with unbalanced-force "
                     "ratio %.3g > solver.static_ratio = %g; the loading stage starts out of equilibrium\n",
                     static_cast<long long>(c.static_max_steps), m.static_ratio(), c.static_ratio);
      } else if (!quiet) {
        std::fprintf(stderr, "fem: geostatic stage: %lld steps to unbalanced-force ratio %.3g (< %g)\n",
                     static_cast<long long>(r.static_steps), m.static_ratio(), c.static_ratio);
      }
      // Displacements from gravity are not settlement: start the loading stage from zero.
      std::fill(m.ux().begin(), m.ux().end(), 0.0);
      std::fill(m.uy().begin(), m.uy().end(), 0.0);
    };
    runner.add(std::move(g));
    // converged lives in the stage's closure; a resume inside the stage re-derives it at the next
    // check (every 32 steps), as the uninterrupted run does.
  }
  {
    run::Stage L;
    L.name = "loading";
    L.steps = steps;
    L.begin = [&] {
      if (!geostatic) m.activate_dashpots();
      add_loads();
      m.reset_time();
      vtk(0, 0.0);
      std::filesystem::remove(out + "/load_displacement.csv");
      ld = std::make_unique<io::CsvWriter>(out + "/load_displacement.csv", header, io::CsvWriter::Append{});
      row();
      std::filesystem::remove(out + "/monitor.csv");
      if (!c.monitors.empty()) mon = std::make_unique<io::CsvWriter>(out + "/monitor.csv", mon_header);
      monitor_rows(0);
    };
    L.resume = [&] {
      r.resumed_from = runner.position().in_stage;
      if (!quiet) std::fprintf(stderr, "fem: resuming at loading step %lld of %lld (t = %.6g s)\n",
                               static_cast<long long>(r.resumed_from), static_cast<long long>(steps), m.time());
      io::CsvWriter::truncate_after(out + "/load_displacement.csv", m.time());
      if (c.vtk) pvd.restore(m.time());
      ld = std::make_unique<io::CsvWriter>(out + "/load_displacement.csv", header, io::CsvWriter::Append{});
      if (!c.monitors.empty()) {
        io::CsvWriter::truncate_after(out + "/monitor.csv", static_cast<double>(runner.position().in_stage));
        mon = std::make_unique<io::CsvWriter>(out + "/monitor.csv", mon_header, io::CsvWriter::Append{});
      }
    };
    L.step = [&] { m.step(r.dt, c.damping); };
    L.observe = [&](std::int64_t s, bool last) {
      monitor_rows(s);
      if (s % c.output_every == 0 || last) {
        row();
        if (s % every_frame == 0 || last) vtk(s, m.time());
      }
    };
    runner.add(std::move(L));
  }
  if (runner.restore() && runner.position().stage < static_cast<std::int64_t>(loading + 1) &&
      !(runner.position().stage == static_cast<std::int64_t>(loading) && runner.position().begun)) {
    r.resumed_from = 0;  // resumed before the loading stage began
    if (!quiet) std::fprintf(stderr, "fem: resuming in stage %s\n", runner.stage_name().c_str());
  }
  const std::int64_t loading_done_before = runner.position().stage == static_cast<std::int64_t>(loading) ? runner.position().in_stage : 0;
  const run::Result rr = runner.run();
  r.finished = rr.finished;
  const std::int64_t loading_done = rr.at.stage > static_cast<std::int64_t>(loading) ? steps
                                    : rr.at.stage == static_cast<std::int64_t>(loading) ? rr.at.in_stage : 0;
  r.steps = loading_done - loading_done_before;
  r.total_steps = loading_done;
  const double loop_s = rr.seconds;
  r.element_steps_per_s = loop_s > 0.0 ? static_cast<double>(rr.steps) * static_cast<double>(m.elements()) / loop_s : 0.0;
  if (ld) ld->flush();
  if (mon) mon->flush();
  {
    io::CsvWriter w(out + "/nodes.csv", "id,x,y,ux,uy,vx,vy");
    for (std::size_t i = 0; i < m.nodes(); ++i) {
      w << static_cast<std::int64_t>(i) << m.mesh().x[i] << m.mesh().y[i] << m.ux()[i] << m.uy()[i] << m.vx()[i] << m.vy()[i];
      w.end_row();
    }
  }
  {
    io::CsvWriter w(out + "/elements.csv", "id,sxx,syy,sxy,szz,plastic_strain");
    for (std::size_t e = 0; e < m.elements(); ++e) {
      const auto st = m.element_stress(e);
      w << static_cast<std::int64_t>(e) << st[0] << st[1] << st[2] << st[3] << m.element_equivalent_plastic_strain(e);
      w.end_row();
      if (m.element_equivalent_plastic_strain(e) > 0.0) ++r.plastic_points;
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ofstream j(out + "/run.json");
  j << "{\n  \"dt_s\": " << r.dt << ",\n  \"static_steps\": " << r.static_steps << ",\n  \"steps\": " << r.total_steps
    << ",\n  \"steps_this_run\": " << r.steps << ",\n  \"resumed_from\": " << r.resumed_from
    << ",\n  \"finished\": " << (r.finished ? "true" : "false") << ",\n  \"static_converged\": "
    << (r.static_converged ? "true" : "false") << ",\n  \"static_ratio\": " << r.static_ratio
    << ",\n  \"elements\": " << m.elements() << ",\n  \"nodes\": " << m.nodes() << ",\n  \"wall_s\": " << r.wall_s
    << ",\n  \"element_steps_per_s\": " << r.element_steps_per_s << ",\n  \"plastic_elements\": " << r.plastic_points
    << ",\n  \"vp_m_per_s\": " << m.material().vp() << ",\n  \"vs_m_per_s\": " << m.material().vs() << "\n}\n";
  return r;
}

}  // namespace ts::fem
