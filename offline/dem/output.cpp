#include "dem/output.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace ts::dem {

namespace {
const char* mode_name(BondBreak m) {
  switch (m) {
    case BondBreak::Tension: return "tension";
    case BondBreak::Shear: return "shear";
    case BondBreak::Lost: return "lost";
    case BondBreak::Intact: break;
  }
  return "intact";
}
}  // namespace

OutputWriter::OutputWriter(const std::string& dir, bool vtk, bool bonds, bool servos,
                           std::vector<MeasureRegion> measures, std::int64_t resume_step,
                           double resume_time, std::size_t events_written, bool clumps, bool csv)
    : dir_(dir), vtk_(vtk), bonds_out_(bonds), measures_(std::move(measures)), events_written_(events_written) {
  std::filesystem::create_directories(dir);
  const bool resume = resume_step >= 0;
  resume_ = resume;
  resume_step_ = resume_step;
  auto open = [&](const std::string& name, const char* header) {
    const std::string path = dir + "/" + name;
    if (!resume) return io::CsvWriter(path, header);
    io::CsvWriter::truncate_after(path, static_cast<double>(resume_step));
    return io::CsvWriter(path, header, io::CsvWriter::Append{});
  };
  if (csv) {
    discs_ = open("discs.csv", "step,time_s,id,x,y,vx,vy,omega,fx,fy,moment,theta");
    walls_ = open("walls.csv", "step,time_s,id,fx,fy,moment,f1x,f1y,f2x,f2y,contacts,x1,y1,x2,y2");
    energy_ = open("energy.csv",
                   "step,time_s,kinetic,strain,friction,viscous,local_damping,"
                   "gravity_work,boundary_work,balance,bond_strain,bond_break,rolling,mass_change,lost");
    if (servos) servo_ = open("servo.csv", "step,time_s,wall,target_pa,measured_pa,velocity,displacement");
    if (!measures_.empty()) stress_ = open("stress.csv", "step,time_s,region,sxx,syy,sxy,syx");
    if (bonds) {
      bonds_ = open("bonds.csv", "step,time_s,a,b,state,fn,fs,moment,sigma,tau,grain");
      breaks_ = open("bond_breaks.csv", "step,time_s,a,b,mode,x,y,grain,sigma,tau,fn,fs,moment,bending_share");
    }
    if (clumps) clumps_ = open("clumps.csv", "step,time_s,id,members,mass,inertia,x,y,theta,vx,vy,omega");
  }
  if (vtk_) {
    std::filesystem::create_directories(dir + "/vtk");
    discs_pvd_ = io::PvdSeries(dir + "/vtk/discs.pvd");
    contacts_pvd_ = io::PvdSeries(dir + "/vtk/contacts.pvd");
    walls_pvd_ = io::PvdSeries(dir + "/vtk/walls.pvd");
    if (bonds_out_) {
      bonds_pvd_ = io::PvdSeries(dir + "/vtk/bonds.pvd");
      breaks_pvd_ = io::PvdSeries(dir + "/vtk/bond_breaks.pvd");
    }
    if (resume) {
      for (io::PvdSeries* p : {&discs_pvd_, &contacts_pvd_, &walls_pvd_, &bonds_pvd_, &breaks_pvd_}) p->restore(resume_time);
    }
  }
}

void OutputWriter::write_step(const World& w) {
  if (!discs_.is_open()) return;
  const std::int64_t step = w.step_index();
  const double t = w.time();
  const Discs& d = w.discs;
  for (std::size_t tag = 0; tag < d.size(); ++tag) {
    const std::size_t i = w.index_of_tag(static_cast<std::int32_t>(tag));
    double vx, vy, om;
    w.sync_velocity(i, vx, vy, om);
    discs_ << step << t << d.id[i] << d.x[i] << d.y[i] << vx << vy << om << d.fx[i] << d.fy[i]
           << d.moment[i] << d.theta[i];
    discs_.end_row();
  }
  for (const Wall& wall : w.walls) {
    walls_ << step << t << wall.id << wall.force.x << wall.force.y << wall.moment
           << wall.force_p1.x << wall.force_p1.y << wall.force_p2.x << wall.force_p2.y
           << static_cast<std::int64_t>(wall.contacts) << wall.p1.x << wall.p1.y << wall.p2.x
           << wall.p2.y;
    walls_.end_row();
  }
  if (w.settings.track_energy) {
    const EnergyLedger e = w.energy();
    energy_ << step << t << e.kinetic << e.strain << e.friction << e.viscous << e.local_damping
            << e.gravity_work << e.boundary_work << e.balance() << e.bond_strain << e.bond_break << e.rolling << e.mass_change << e.lost;
    energy_.end_row();
  }
  if (servo_.is_open()) {
    for (const Servo& s : w.servos) {
      servo_ << step << t << s.wall_id << s.target << s.measured << s.velocity
             << s.displacement;
      servo_.end_row();
    }
  }
  if (clumps_.is_open()) {
    const Clumps& c = w.clumps;
    for (std::size_t k = 0; k < c.size(); ++k) {
      double vx, vy, om;
      w.clump_sync_velocity(k, vx, vy, om);
      clumps_ << step << t << c.id[k] << static_cast<std::int64_t>(c.member_start[k + 1] - c.member_start[k]) << c.mass[k]
              << c.inertia[k] << c.x[k] << c.y[k] << c.theta[k] << vx << vy << om;
      clumps_.end_row();
    }
  }
  for (const MeasureRegion& m : measures_) {
    const Stress2 st = love_weber(w, m.xmin, m.xmax, m.ymin, m.ymax);
    stress_ << step << t << std::string_view(m.name) << st.xx << st.yy << st.xy << st.yx;
    stress_.end_row();
  }
  if (bonds_.is_open()) {
    const Bonds& b = w.bonds;
    for (std::size_t k = 0; k < b.size(); ++k) {
      const std::size_t ia = w.index_of_tag(b.tag_a[k]), ib = w.index_of_tag(b.tag_b[k]);
      const bool intact = b.state[k] == 0;
      const double fn = intact ? b.fn[k] : 0.0, fs = intact ? b.fs[k] : 0.0;
      const double m = intact ? b.moment[k] : 0.0;
      bonds_ << step << t << d.id[ia] << d.id[ib]
             << std::string_view(mode_name(static_cast<BondBreak>(b.state[k]))) << fn << fs << m
             << fn / b.area[k] + std::fabs(m) * b.radius[k] / b.inertia[k]
             << std::fabs(fs) / b.area[k] << b.grain[k];
      bonds_.end_row();
    }
    write_breaks(w);
  }
}

void OutputWriter::write_breaks(const World& w) {
  for (; events_written_ < w.bond_events.size(); ++events_written_) {
    const BondEvent& e = w.bond_events[events_written_];
    breaks_ << e.step << e.time << e.disc_a << e.disc_b << std::string_view(mode_name(e.mode)) << e.x
            << e.y << e.grain << e.sigma << e.tau << e.fn << e.fs << e.moment << e.bending_share;
    breaks_.end_row();
  }
}

void OutputWriter::write_vtk(const World& w) {
  if (!vtk_) return;
  char name[64];
  std::snprintf(name, sizeof name, "%010lld", static_cast<long long>(w.step_index()));
  const std::string stem(name);
  const Discs& d = w.discs;
  const std::size_t n = d.size();
  {
    io::VtkPolyData pd;
    pd.points.reserve(3 * n);
    io::VtkArray radius{"radius", 1, {}}, vel{"velocity", 3, {}}, force{"force", 3, {}},
        id{"id", 1, {}}, spin{"omega", 1, {}}, fixed{"fixed", 1, {}}, grain{"grain", 1, {}};
    for (std::size_t tag = 0; tag < n; ++tag) {
      const std::size_t i = w.index_of_tag(static_cast<std::int32_t>(tag));
      double vx, vy, om;
      w.sync_velocity(i, vx, vy, om);
      pd.points.insert(pd.points.end(), {d.x[i], d.y[i], 0.0});
      radius.values.push_back(d.radius[i]);
      vel.values.insert(vel.values.end(), {vx, vy, 0.0});
      force.values.insert(force.values.end(), {d.fx[i], d.fy[i], 0.0});
      id.values.push_back(static_cast<double>(d.id[i]));
      spin.values.push_back(om);
      fixed.values.push_back(d.fixed[i]);
      grain.values.push_back(static_cast<double>(d.grain[i]));
    }
    pd.point_data = {radius, vel, force, id, spin, fixed, grain};
    io::write_vtp(dir_ + "/vtk/discs_" + stem + ".vtp", pd);
    discs_pvd_.add(w.time(), "discs_" + stem + ".vtp");
  }
  {
    io::VtkPolyData pd;
    io::VtkArray fn{"normal_force", 1, {}}, fs{"shear_force", 1, {}}, fm{"force_magnitude", 1, {}};
    for (const ContactView& c : w.contacts()) {
      const auto base = static_cast<std::int64_t>(pd.points.size() / 3);
      pd.points.insert(pd.points.end(), {c.xi, c.yi, 0.0, c.xj, c.yj, 0.0});
      pd.lines.insert(pd.lines.end(), {base, base + 1});
      fn.values.push_back(c.fn);
      fs.values.push_back(c.fs);
      fm.values.push_back(std::hypot(c.fn, c.fs));
    }
    pd.cell_data = {fn, fs, fm};
    if (pd.lines.empty()) pd.points.clear();
    io::write_vtp(dir_ + "/vtk/contacts_" + stem + ".vtp", pd);
    contacts_pvd_.add(w.time(), "contacts_" + stem + ".vtp");
  }
  if (!w.walls.empty()) {
    io::VtkPolyData pd;
    io::VtkArray force{"force", 3, {}}, id{"id", 1, {}};
    for (const Wall& wall : w.walls) {
      const auto base = static_cast<std::int64_t>(pd.points.size() / 3);
      pd.points.insert(pd.points.end(), {wall.p1.x, wall.p1.y, 0.0, wall.p2.x, wall.p2.y, 0.0});
      pd.lines.insert(pd.lines.end(), {base, base + 1});
      force.values.insert(force.values.end(), {wall.force.x, wall.force.y, 0.0});
      id.values.push_back(static_cast<double>(wall.id));
    }
    pd.cell_data = {force, id};
    io::write_vtp(dir_ + "/vtk/walls_" + stem + ".vtp", pd);
    walls_pvd_.add(w.time(), "walls_" + stem + ".vtp");
  }
  if (bonds_out_) write_bonds_vtk(w, stem);
}

void OutputWriter::write_bonds_vtk(const World& w, const std::string& stem) {
  const Bonds& b = w.bonds;
  const Discs& d = w.discs;
  io::VtkPolyData pd;
  io::VtkArray ratio{"stress_ratio", 1, {}}, fn{"normal_force", 1, {}}, grain{"grain", 1, {}};
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (b.state[k]) continue;
    const std::size_t ia = w.index_of_tag(b.tag_a[k]), ib = w.index_of_tag(b.tag_b[k]);
    const auto base = static_cast<std::int64_t>(pd.points.size() / 3);
    pd.points.insert(pd.points.end(), {d.x[ia], d.y[ia], 0.0, d.x[ib], d.y[ib], 0.0});
    pd.lines.insert(pd.lines.end(), {base, base + 1});
    const double sigma = b.fn[k] / b.area[k] + std::fabs(b.moment[k]) * b.radius[k] / b.inertia[k];
    const double tau = std::fabs(b.fs[k]) / b.area[k];
    ratio.values.push_back(std::max(sigma / b.tensile_strength[k], tau / b.shear_strength[k]));
    fn.values.push_back(b.fn[k]);
    grain.values.push_back(static_cast<double>(b.grain[k]));
  }
  pd.cell_data = {ratio, fn, grain};
  if (pd.lines.empty()) pd.points.clear();
  io::write_vtp(dir_ + "/vtk/bonds_" + stem + ".vtp", pd);
  bonds_pvd_.add(w.time(), "bonds_" + stem + ".vtp");
  io::VtkPolyData br;
  io::VtkArray mode{"mode", 1, {}}, step{"step", 1, {}};
  for (const BondEvent& e : w.bond_events) {
    br.points.insert(br.points.end(), {e.x, e.y, 0.0});
    mode.values.push_back(static_cast<double>(e.mode));
    step.values.push_back(static_cast<double>(e.step));
  }
  br.point_data = {mode, step};
  io::write_vtp(dir_ + "/vtk/bond_breaks_" + stem + ".vtp", br);
  breaks_pvd_.add(w.time(), "bond_breaks_" + stem + ".vtp");
}

void OutputWriter::write_contacts(const World& w) {
  io::CsvWriter c(dir_ + "/contacts.csv", "i,j,fn,fs,kind,cx,cy");
  for (const ContactView& v : w.contacts()) {
    c << v.i << v.j << v.fn << v.fs << std::string_view(v.wall ? "wall" : "disc") << v.cx << v.cy;
    c.end_row();
  }
}

void OutputWriter::set_monitors(std::vector<Monitor> monitors) {
  monitors_ = std::move(monitors);
  if (monitors_.empty()) return;
  const std::string path = dir_ + "/monitor.csv";
  const char* header = "step,time_s,monitor,kind,id,x,y,vx,vy,omega,fx,fy,moment";
  if (!resume_) {
    monitor_ = io::CsvWriter(path, header);
    return;
  }
  io::CsvWriter::truncate_after(path, static_cast<double>(resume_step_));
  monitor_ = io::CsvWriter(path, header, io::CsvWriter::Append{});
}

void OutputWriter::write_monitors(const World& w) {
  const std::int64_t step = w.step_index();
  const double t = w.time();
  for (const Monitor& m : monitors_) {
    if (step % m.every != 0) continue;
    const std::string_view name(m.name);
    for (std::int32_t tag : m.disc_tags) {
      const std::size_t i = w.index_of_tag(tag);
      double vx, vy, om;
      w.sync_velocity(i, vx, vy, om);
      const Discs& d = w.discs;
      monitor_ << step << t << name << std::string_view("disc") << d.id[i] << d.x[i] << d.y[i] << vx << vy << om << d.fx[i]
               << d.fy[i] << d.moment[i];
      monitor_.end_row();
    }
    for (std::size_t k : m.walls) {
      const Wall& x = w.walls[k];
      monitor_ << step << t << name << std::string_view("wall") << x.id << 0.5 * (x.p1.x + x.p2.x) << 0.5 * (x.p1.y + x.p2.y)
               << 0.5 * (x.v1.x + x.v2.x) << 0.5 * (x.v1.y + x.v2.y) << 0.0 << x.force.x << x.force.y << x.moment;
      monitor_.end_row();
    }
    for (std::size_t c : m.clumps) {
      double vx, vy, om;
      w.clump_sync_velocity(c, vx, vy, om);
      const Clumps& cl = w.clumps;
      monitor_ << step << t << name << std::string_view("clump") << cl.id[c] << cl.x[c] << cl.y[c] << vx << vy << om << cl.fx[c]
               << cl.fy[c] << cl.moment[c];
      monitor_.end_row();
    }
  }
}

void OutputWriter::flush() {
  if (monitor_.is_open()) monitor_.flush();
  if (servo_.is_open()) servo_.flush();
  if (stress_.is_open()) stress_.flush();
  if (breaks_.is_open()) breaks_.flush();
  if (bonds_.is_open()) bonds_.flush();
  if (clumps_.is_open()) clumps_.flush();
  discs_.flush();  // (a writer that is not open, csv = false, does nothing)
  walls_.flush();
  energy_.flush();
}

}  // namespace ts::dem
