// World: set-up (parameters, checks, stages), the time-step estimate and the step itself.
// The parts of a step live in their own files: world_neighbors.cpp (Verlet list, history,
// reordering), world_forces.cpp (pair, wall and bond kernels and the gather),
// world_integrate.cpp (leapfrog of discs and clumps), world_diagnostics.cpp (energy, contacts,
// blow-up report), checkpoint.cpp (save/load).
#include "dem/world.hpp"

#include <omp.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

#include "dem/contact_rolling.hpp"

namespace ts::dem {

double EnergyLedger::scale() const {
  return std::max({std::fabs(initial), kinetic, strain, friction + viscous + local_damping,
                   std::fabs(gravity_work), std::fabs(boundary_work), 1e-300});
}

// ---------------------------------------------------------------------------------------------
// Set-up

void World::derive_parameters() {
  const std::size_t m = materials.size();
  pair_table_.assign(m * m, ContactParams{});
  max_damping_ratio_ = 0.0;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      pair_table_[a * m + b] = combine_discs(materials[a], materials[b], settings.stiffness_mode);
    }
  }
  wall_table_.assign(walls.size() * m, ContactParams{});
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Wall& W = walls[w];
    for (std::size_t a = 0; a < m; ++a) {
      const Material& M = materials[a];
      ContactParams p;
      if (settings.stiffness_mode == StiffnessMode::Ball) {
        p.kn = series(W.kn, M.kn);
        p.ks = series(W.ks, M.ks);
      } else {
        p.kn = W.kn;
        p.ks = W.ks;
      }
      p.friction = std::min(W.friction, M.friction);
      p.normal_damping_ratio =
          W.normal_damping_ratio >= 0.0 ? W.normal_damping_ratio : M.normal_damping_ratio;
      p.shear_damping_ratio =
          W.shear_damping_ratio >= 0.0 ? W.shear_damping_ratio : M.shear_damping_ratio;
      p.rolling_friction = W.rolling_friction >= 0.0 ? W.rolling_friction : M.rolling_friction;
      p.rolling_stiffness = M.rolling_stiffness;
      wall_table_[w * m + a] = p;
    }
  }
  any_dashpot_ = false;
  any_rolling_ = false;
  auto note = [&](const ContactParams& p) {
    any_rolling_ = any_rolling_ || p.rolling_friction > 0.0;
    max_damping_ratio_ = std::max({max_damping_ratio_, p.normal_damping_ratio,
                                   p.shear_damping_ratio});
    any_dashpot_ = any_dashpot_ || p.normal_damping_ratio > 0.0 || p.shear_damping_ratio > 0.0;
  };
  for (const auto& p : pair_table_) note(p);
  for (const auto& p : wall_table_) note(p);
}

void World::initialize() {
  setup();
  step_ = 0;
  time_ = 0.0;
  time_base_ = 0.0;
  step_base_ = 0;
  first_kick_ = true;
  ledger_ = EnergyLedger{};
  rebuild();
  estimate_dt(true);
  compute_forces();
  initialized_ = true;
  EnergyLedger e0 = energy();
  ledger_.initial = e0.kinetic + e0.strain + e0.bond_strain;
}

// Between stages: bodies, walls, materials or settings changed; time, step, contact history and
// the ledger go on. The stored and kinetic energy the change adds (new bodies, stiffer springs)
// is work done on the system by whoever changed it: booked as boundary work.
void World::reconfigure() {
  if (!initialized_) {
    initialize();
    return;
  }
  const EnergyLedger before = energy();
  setup();
  rebuild();
  time_base_ = time_;  // the step may change: time goes on from here
  step_base_ = step_;
  estimate_dt(true);
  compute_forces();
  const EnergyLedger after = energy();
  ledger_.boundary_work += (after.kinetic + after.strain + after.bond_strain) -
                           (before.kinetic + before.strain + before.bond_strain);
}

// What initialize and reconfigure share: checks, cell images, wall vertices, tag index, bond
// geometry, clumps, drives and the contact parameter tables.
void World::setup() {
  if (materials.empty()) throw std::invalid_argument("no materials defined");
  const std::size_t n = discs.size();
  double rmin = 1e300, rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(discs.radius[i] > 0.0) || !std::isfinite(discs.radius[i])) {
      throw std::invalid_argument("disc " + std::to_string(discs.id[i]) + ": radius must be > 0");
    }
    if (discs.material[i] < 0 || static_cast<std::size_t>(discs.material[i]) >= materials.size()) {
      throw std::invalid_argument("disc " + std::to_string(discs.id[i]) + ": unknown material");
    }
    rmin = std::min(rmin, discs.radius[i]);
    rmax = std::max(rmax, discs.radius[i]);
  }
  skin_ = settings.skin > 0.0 ? settings.skin : (n > 0 ? 0.25 * rmin : 0.0);
  const double reach = 2.0 * (2.0 * rmax + skin_);
  if (cell.px && !(cell.lx() > reach)) {
    throw std::invalid_argument("periodic cell in x is too small: length " +
                                std::to_string(cell.lx()) + " m must exceed 2 (2 r_max + skin) = " +
                                std::to_string(reach) + " m");
  }
  if (cell.py && !(cell.ly() > reach)) {
    throw std::invalid_argument("periodic cell in y is too small: length " +
                                std::to_string(cell.ly()) + " m must exceed 2 (2 r_max + skin) = " +
                                std::to_string(reach) + " m");
  }
  for (int code = 0; code < 9; ++code) {
    shift_x_[code] = cell.px ? (code % 3 - 1) * cell.lx() : 0.0;
    shift_y_[code] = cell.py ? (code / 3 - 1) * cell.ly() : 0.0;
  }
  for (std::size_t a = 0; a < walls.size(); ++a) {
    if (walls[a].id < INT32_MIN || walls[a].id > INT32_MAX) {
      throw std::invalid_argument("wall " + std::to_string(walls[a].id) + ": id must fit in 32 bits");
    }
    for (std::size_t b = 0; b < a; ++b) {
      if (walls[a].id == walls[b].id) throw std::invalid_argument("wall " + std::to_string(walls[a].id) + ": duplicate id");
    }
  }
  double extent = 1.0;
  for (const Wall& w : walls) extent = std::max({extent, std::fabs(w.p1.x), std::fabs(w.p1.y),
                                                 std::fabs(w.p2.x), std::fabs(w.p2.y)});
  assign_vertex_ownership(walls, 1e-9 * extent);
  for (Wall& w : walls) {
    w.p1_build = w.p1;
    w.p2_build = w.p2;
  }
  index_of_tag_.resize(n);
  for (std::size_t i = 0; i < n; ++i) index_of_tag_[static_cast<std::size_t>(discs.tag[i])] =
      static_cast<std::int32_t>(i);
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    const std::int32_t ta = bonds.tag_a[b], tb = bonds.tag_b[b];
    if (ta < 0 || tb < 0 || static_cast<std::size_t>(ta) >= n || static_cast<std::size_t>(tb) >= n ||
        ta == tb) {
      throw std::invalid_argument("bond " + std::to_string(b) + ": needs two different discs");
    }
    const std::size_t ia = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(ta)]);
    const std::size_t ib = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(tb)]);
    const double R = bonds.radius_multiplier[b] * std::min(discs.radius[ia], discs.radius[ib]);
    bonds.radius[b] = R;
    bonds.area[b] = bond_area(bonds.radius_multiplier[b], discs.radius[ia], discs.radius[ib]);
    bonds.inertia[b] = 2.0 / 3.0 * R * R * R;
  }
  setup_clumps();
  setup_drives(*this);
  resolve_servo_walls(*this);
  derive_parameters();
  setup_discs_ = discs.size();
  setup_clumps_ = clumps.size();
  setup_bonds_ = bonds.size();
}

void World::estimate_dt(bool first) {
  const std::size_t n = discs.size();
  scratch_kt_.assign(n, 0.0);
  scratch_kr_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t j = static_cast<std::size_t>(pairs_.j[static_cast<std::size_t>(p)]);
      const ContactParams& cp = pair_params(i, j);
      const double k = std::max(cp.kn, cp.ks);
      scratch_kt_[i] += k;
      scratch_kt_[j] += k;
      scratch_kr_[i] += cp.ks * discs.radius[i] * discs.radius[i];
      scratch_kr_[j] += cp.ks * discs.radius[j] * discs.radius[j];
      if (cp.rolling_friction > 0.0) {
        const double kr = RollingLaw::stiffness(cp.rolling_stiffness, cp.kn, cp.rolling_friction,
                                                series(discs.radius[i], discs.radius[j]));
        scratch_kr_[i] += kr;
        scratch_kr_[j] += kr;
      }
    }
    for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
      const ContactParams& cp =
          wall_params(static_cast<std::size_t>(wall_pairs_.wall[static_cast<std::size_t>(e)]), i);
      scratch_kt_[i] += std::max(cp.kn, cp.ks);
      scratch_kr_[i] += cp.ks * discs.radius[i] * discs.radius[i] +
                        RollingLaw::stiffness(cp.rolling_stiffness, cp.kn, cp.rolling_friction, discs.radius[i]);
    }
  }
  // Parallel bonds add translational k A and rotational kn I (+ ks A r^2 through the lever).
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (bonds.state[b]) continue;
    const std::size_t ia = static_cast<std::size_t>(bond_ia_[b]);
    const std::size_t ib = static_cast<std::size_t>(bond_ib_[b]);
    const double kt = std::max(bonds.kn[b], bonds.ks[b]) * bonds.area[b];
    for (std::size_t i : {ia, ib}) {
      scratch_kt_[i] += kt;
      scratch_kr_[i] += bonds.kn[b] * bonds.inertia[b] +
                        bonds.ks[b] * bonds.area[b] * discs.radius[i] * discs.radius[i];
    }
  }
  // Stiffest partner each material can meet, for discs with few listed neighbours.
  const std::size_t m = materials.size();
  std::vector<double> kmax(m, 0.0), ksmax(m, 0.0);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      kmax[a] = std::max({kmax[a], pair_table_[a * m + b].kn, pair_table_[a * m + b].ks});
      ksmax[a] = std::max(ksmax[a], pair_table_[a * m + b].ks);
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      kmax[a] = std::max({kmax[a], wall_table_[w * m + a].kn, wall_table_[w * m + a].ks});
      ksmax[a] = std::max(ksmax[a], wall_table_[w * m + a].ks);
    }
  }
  const double zmin = std::max(1, settings.min_coordination);
  const double z = max_damping_ratio_;
  // Dashpots lower the stable step of an oscillator by sqrt(1 + zeta^2) - zeta.
  const double damping_factor = std::sqrt(1.0 + z * z) - z;
  double dt_min = 1e300;
  const bool scale = settings.mass_scaling && settings.mass_scaling_dt > 0.0;
  const double target = scale ? settings.mass_scaling_dt / (settings.dt_safety * damping_factor)
                              : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (discs.fixed[i] == 1) continue;
    const std::size_t a = static_cast<std::size_t>(discs.material[i]);
    const double r2 = discs.radius[i] * discs.radius[i];
    const double kt = std::max(scratch_kt_[i], zmin * kmax[a]);
    const double kr = std::max(scratch_kr_[i], zmin * ksmax[a] * r2);
    double m_in = discs.mass[i], i_in = discs.inertia[i];
    if (scale && discs.fixed[i] == 0) {
      m_in = std::max(m_in, kt * target * target);
      i_in = std::max(i_in, kr * target * target);
      discs.inv_mass[i] = 1.0 / m_in;
      discs.inv_inertia[i] = 1.0 / i_in;
    }
    double dti = kt > 0.0 ? std::sqrt(m_in / kt) : 1e300;
    if (kr > 0.0) dti = std::min(dti, std::sqrt(i_in / kr));
    dt_min = std::min(dt_min, dti);
  }
  dt_estimate_ = dt_min * damping_factor;
  if (scale) {
    dt_ = settings.mass_scaling_dt;
  } else if (settings.dt > 0.0) {
    dt_ = settings.dt;
    if (first && dt_ > dt_estimate_ && dt_estimate_ < 1e299) {
      std::fprintf(stderr,
                   "warning: dt = %.3g s exceeds the stable-step estimate %.3g s "
                   "(sqrt(m/k) over all discs); the run may blow up\n",
                   dt_, dt_estimate_);
    }
  } else {
    const double proposed = dt_estimate_ < 1e299 ? settings.dt_safety * dt_estimate_ : 1e-4;
    // The automatic step may only shrink during a run (packing raises coordination).
    const double next = first ? proposed : std::min(dt_, proposed);
    if (next != dt_) {
      time_base_ = time_;
      step_base_ = step_;
    }
    dt_ = next;
  }
}


// One parallel region per step: integrate, (serially) book-keep and rebuild if needed, then the
// force pass. Exceptions may not cross the region, so a blow-up is flagged and raised after it.
void World::step() {
  for (const FixPtr& f : fixes_) f->before_step(*this);
  bool finite = true;
#pragma omp parallel num_threads(threads_)
  {
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t T = static_cast<std::size_t>(omp_get_num_threads());
    integrate_part(t, T);
#pragma omp barrier
#pragma omp single
    {
      finite = finish_integrate();
      if (finite && needs_rebuild()) rebuild();
    }
    if (finite) force_part(t, T);
  }
  if (!finite) report_blow_up();
  finish_forces();
  for (std::size_t k = kBuiltinFixes; k < fixes_.size(); ++k) fixes_[k]->after_forces(*this);
}

namespace {
// The built-in fixes, first at every step in this order: loads and drives, then servos.
class LoadsFix final : public Fix {
 public:
  std::string name() const override { return "loads"; }
  void before_step(World& w) override {
    if (!w.loads.empty() || !w.drives.empty()) apply_loads(w);
  }
};
class ServosFix final : public Fix {
 public:
  std::string name() const override { return "servos"; }
  void before_step(World& w) override {
    if (!w.servos.empty()) update_servos(w, w.servos);
  }
};
}  // namespace

std::vector<FixPtr> World::builtin_fixes() { return {std::make_shared<LoadsFix>(), std::make_shared<ServosFix>()}; }

void World::add_fix(FixPtr f) {
  if (!f) throw std::invalid_argument("add_fix: null fix");
  for (std::size_t k = 0; k < fixes_.size(); ++k)
    if (fixes_[k]->name() == f->name()) throw std::invalid_argument("add_fix: a fix named \"" + f->name() + "\" exists");
  fixes_.push_back(std::move(f));
}

bool World::remove_fix(const std::string& name) {
  for (std::size_t k = kBuiltinFixes; k < fixes_.size(); ++k) {
    if (fixes_[k]->name() != name) continue;
    fixes_.erase(fixes_.begin() + static_cast<std::ptrdiff_t>(k));
    return true;
  }
  return false;
}

void World::set_wall_nodes(std::size_t w, Vec2 p1, Vec2 p2, Vec2 v1, Vec2 v2) {
  Wall& W = walls.at(w);
  W.p1 = p1;
  W.p2 = p2;
  W.v1 = v1;
  W.v2 = v2;
  const Vec2 d1 = W.p1 - W.p1_build, d2 = W.p2 - W.p2_build;
  max_wall_disp_ = std::max({max_wall_disp_, std::sqrt(dot(d1, d1)), std::sqrt(dot(d2, d2))});
}


}  // namespace ts::dem
