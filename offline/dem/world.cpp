// World: set-up (checks, stages) and the step itself.
// The parts of a step live in their own files: world_neighbors.cpp (Verlet list, history,
// reordering), world_forces.cpp (pair, wall and bond kernels and the gather),
// world_integrate.cpp (leapfrog of discs and clumps), world_diagnostics.cpp (energy, contacts,
// blow-up report), world_parameters.cpp (contact parameter tables, stable-step estimate),
// checkpoint.cpp (save/load).
#include "dem/world.hpp"
#include "dem/world_detail.hpp"


#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace ts::dem {

double EnergyLedger::scale() const {
  return std::max({std::fabs(initial), kinetic, strain, friction + viscous + local_damping,
                   std::fabs(gravity_work), std::fabs(boundary_work), 1e-300});
}

// ---------------------------------------------------------------------------------------------
// Set-up

void World::initialize() {
  setup();
  step_ = 0;
  time_ = 0.0;
  time_base_ = 0.0;
  step_base_ = 0;
  first_kick_ = true;
  rebuild();
  // After the rebuild: on a world initialized before, it re-derives scaled masses and would book
  // their change into the new ledger.
  ledger_ = EnergyLedger{};
  for (Wall& W : walls) W.work = 0.0;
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
  // The rebuild re-derives scaled masses (estimate_dt): the kinetic energy that changes is in
  // after - before below, not a mass_change as well.
  const double mass_change = ledger_.mass_change;
  rebuild();
  ledger_.mass_change = mass_change;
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
  if (!(settings.domain.xlo < settings.domain.xhi) || !(settings.domain.ylo < settings.domain.yhi)) {
    throw std::invalid_argument("domain: needs xlo < xhi and ylo < yhi");
  }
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
  any_surface_ = std::any_of(walls.begin(), walls.end(), [](const Wall& w) { return w.surface > 0; });
  // A surface's segments share their contact coefficients: its one contact moves between them, and
  // a stiffness that changed at a switch would create or destroy the contact's stored energy.
  for (std::size_t a = 0; a < walls.size(); ++a) {
    if (walls[a].surface == 0) continue;
    for (std::size_t b = 0; b < a; ++b) {
      if (walls[b].surface != walls[a].surface) continue;
      const ContactLaw::WallCoefficients& A = walls[a];
      const ContactLaw::WallCoefficients& B = walls[b];
      if (std::memcmp(&A, &B, sizeof A) != 0)
        throw std::invalid_argument("wall " + std::to_string(walls[a].id) + ": a segment of surface " + std::to_string(walls[a].surface) +
                                    " with contact coefficients other than wall " + std::to_string(walls[b].id) +
                                    "'s (the segments of a surface share kn, ks, friction, damping and rolling)");
      break;
    }
  }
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
  // A free disc starts inside the domain (leaving it during the run retires it). Checked once
  // clumps and drives have marked their discs, and only for discs new since the last set-up: a
  // leaving disc that waits for what it touches is outside at a reconfigure, legitimately.
  for (std::size_t i = initialized_ ? setup_discs_ : 0; i < n; ++i) {
    if (discs.fixed[i] == 0 && discs.prescribed[i] == 0 && outside_domain(discs.x[i], discs.y[i])) {
      throw std::invalid_argument("disc " + std::to_string(discs.id[i]) + " at (" + std::to_string(discs.x[i]) + ", " +
                                  std::to_string(discs.y[i]) + ") m: outside the domain");
    }
  }
  resolve_servo_walls(*this);
  derive_parameters();
  // Whether any degree of freedom is prescribed (a fixed disc, a velocity drive): their reactions'
  // work has a second half after each force pass (finish_forces).
  any_prescribed_ = false;
  for (std::size_t i = 0; i < n; ++i) any_prescribed_ = any_prescribed_ || discs.fixed[i] == 1 || (discs.fixed[i] == 0 && discs.prescribed[i] != 0);
  setup_discs_ = discs.size();
  setup_clumps_ = clumps.size();
  setup_bonds_ = bonds.size();
}

// One parallel region per step (none on one thread): integrate, (serially) book-keep and rebuild
// if needed, then the force pass. Exceptions may not cross the region, so a blow-up is flagged
// and raised after it.
void World::step() {
  const bool prof = settings.profile;
  ProfileClock clock(prof);
  for (const FixPtr& f : fixes_) f->before_step(*this);
  clock.lap(profile.fixes);
  bool finite = true;
  if (dof_code_.size() != discs.size()) dof_code_.resize(discs.size());  // only when the disc count changed
  if (plain_.size() != discs.size()) index_grown();
  auto part = [&](std::size_t t, std::size_t T) {
    integrate_part(t, T);
#pragma omp barrier
#pragma omp single
    {
      finite = finish_integrate();
      clock.lap(profile.integrate);
      if (finite && needs_rebuild()) rebuild();
      clock.lap(profile.rebuild);
    }
    if (finite) force_part(t, T, t == 0 ? &clock : nullptr);
  };
  detail::in_team(threads_, part);
  if (!finite) report_blow_up();
  finish_forces();
  clock.lap(profile.finish);
  for (std::size_t k = kBuiltinFixes; k < fixes_.size(); ++k) fixes_[k]->after_forces(*this);
  clock.lap(profile.fixes);
  if (prof) ++profile.steps;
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
