// World: what is read off the state between steps: synchronous velocities, the energy ledger,
// contact lists for output, and the blow-up report.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "dem/world.hpp"
#include "dem/world_detail.hpp"

namespace ts::dem {

using detail::sign_of;


void World::clump_sync_velocity(std::size_t c, double& vx, double& vy, double& w) const {
  vx = clumps.vx[c];
  vy = clumps.vy[c];
  w = clumps.omega[c];
  if (first_kick_) return;
  double Fx, Fy, M;
  clump_resultant(c, Fx, Fy, M);
  const double alpha = settings.local_damping;
  const double ax = (Fx - alpha * std::fabs(Fx) * sign_of(vx)) / clumps.mass[c];
  const double ay = (Fy - alpha * std::fabs(Fy) * sign_of(vy)) / clumps.mass[c];
  const double aw = (M - alpha * std::fabs(M) * sign_of(w)) / clumps.inertia[c];
  vx += 0.5 * dt_ * ax;
  vy += 0.5 * dt_ * ay;
  w += 0.5 * dt_ * aw;
}

void World::sync_velocity(std::size_t i, double& vxo, double& vyo, double& wo) const {
  vxo = discs.vx[i];
  vyo = discs.vy[i];
  wo = discs.omega[i];
  if (discs.fixed[i] == 2) {  // the rigid-body velocity of the clump's synchronous motion
    const std::size_t c = static_cast<std::size_t>(discs.clump[i]);
    double vx, vy, w;
    clump_sync_velocity(c, vx, vy, w);
    vxo = vx - w * (discs.y[i] - clumps.y[c]);
    vyo = vy + w * (discs.x[i] - clumps.x[c]);
    wo = w;
    return;
  }
  if (first_kick_ || discs.fixed[i]) return;  // prescribed
  const double alpha = settings.local_damping;
  const std::uint8_t pm = discs.prescribed[i];  // driven degrees of freedom keep their value
  const double Fx = discs.fx[i] + discs.mass[i] * settings.gravity.x + discs.ext_fx[i];
  const double Fy = discs.fy[i] + discs.mass[i] * settings.gravity.y + discs.ext_fy[i];
  const double M = discs.moment[i] + discs.ext_m[i];
  const double ax = (pm & 1) ? 0.0 : (Fx - alpha * std::fabs(Fx) * sign_of(vxo)) * discs.inv_mass[i];
  const double ay = (pm & 2) ? 0.0 : (Fy - alpha * std::fabs(Fy) * sign_of(vyo)) * discs.inv_mass[i];
  const double aw = (pm & 4) ? 0.0 : (M - alpha * std::fabs(M) * sign_of(wo)) * discs.inv_inertia[i];
  vxo += 0.5 * dt_ * ax;
  vyo += 0.5 * dt_ * ay;
  wo += 0.5 * dt_ * aw;
}

EnergyLedger World::energy() const {
  EnergyLedger e = ledger_;
  e.kinetic = 0.0;
  e.strain = 0.0;
  // Over the bodies of the last set-up: between a change of bodies and World::reconfigure the
  // new ones are not indexed yet (reconfigure measures the energy before the change).
  const std::size_t n = std::min(discs.size(), setup_discs_);
  for (std::size_t i = 0; i < n; ++i) {
    if (discs.fixed[i]) continue;
    double vx, vy, w;
    sync_velocity(i, vx, vy, w);
    // A driven degree of freedom is a boundary, as a fixed disc is: its motion is not the
    // system's kinetic energy (the drive's reaction work is booked instead).
    const std::uint8_t pm = discs.prescribed[i];
    e.kinetic += 0.5 * (((pm & 1) ? 0.0 : vx * vx) + ((pm & 2) ? 0.0 : vy * vy)) / discs.inv_mass[i] +
                 ((pm & 4) ? 0.0 : 0.5 * w * w / discs.inv_inertia[i]);
  }
  for (std::size_t c = 0; c < std::min(clumps.size(), setup_clumps_); ++c) {
    double vx, vy, w;
    clump_sync_velocity(c, vx, vy, w);
    e.kinetic += 0.5 * clumps.mass[c] * (vx * vx + vy * vy) + 0.5 * clumps.inertia[c] * w * w;
  }
  // Stored contact energy: each sub-model's, at the overlap and history of the last force pass.
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) e.strain += pair_energy(i, static_cast<std::size_t>(p));
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q) e.strain += wall_energy(i, static_cast<std::size_t>(q));
  }
  for (std::size_t b = 0; b < std::min(bonds.size(), setup_bonds_); ++b)
    if (!bonds.state[b]) e.bond_strain += bond_energy(b);
  return e;
}

double World::pair_energy(std::size_t i, std::size_t p) const {
  if (pair_ov_[p] < 0.0) return 0.0;
  const std::size_t j = static_cast<std::size_t>(pairs_.j[p]);
  return ContactLaw::stored_energy(pair_params(i, j), pair_ov_[p], series(discs.radius[i], discs.radius[j]), history_at(pair_hist_, p).data());
}

double World::wall_energy(std::size_t i, std::size_t q) const {
  if (!wactive_[q]) return 0.0;
  return ContactLaw::stored_energy(wall_params(static_cast<std::size_t>(wall_pairs_.wall[q]), i), wov_[q], discs.radius[i],
                                   history_at(wall_hist_, q).data());
}

double World::bond_energy(std::size_t b) const {
  const double A = bonds.area[b], I = bonds.inertia[b];
  return bond_stored_energy(bonds.fn[b], bonds.fs[b], bonds.moment[b], bonds.kn[b] * A, bonds.ks[b] * A, bonds.kn[b] * I);
}

std::vector<ContactView> World::contacts() const {
  std::vector<ContactView> out;
  const std::size_t n = discs.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      const double overlap = pair_ov_[pu];  // as the force pass found it
      if (overlap < 0.0) continue;
      const double dx = discs.x[j] + shift_x_[pairs_.image[pu]] - discs.x[i];
      const double dy = discs.y[j] + shift_y_[pairs_.image[pu]] - discs.y[i];
      const double d = std::sqrt(dx * dx + dy * dy);
      ContactView c;
      c.i = discs.id[i];
      c.j = discs.id[j];
      const ContactParams& cp = pair_params(i, j);
      c.fn = ContactLaw::normal_force(cp, overlap, series(discs.radius[i], discs.radius[j]));
      c.fs = ContactLaw::shear_force(cp, history_at(pair_hist_, pu).data());
      c.fx = out_fx_[pu];
      c.fy = out_fy_[pu];
      const double a = discs.radius[i] - 0.5 * overlap;
      c.xi = discs.x[i];
      c.yi = discs.y[i];
      c.xj = discs.x[i] + dx;
      c.yj = discs.y[i] + dy;
      c.cx = d > 0 ? discs.x[i] + a * dx / d : discs.x[i];
      c.cy = d > 0 ? discs.y[i] + a * dy / d : discs.y[i];
      out.push_back(c);
    }
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q) {
      const std::size_t qu = static_cast<std::size_t>(q);
      if (!wactive_[qu]) continue;
      const std::size_t wi = static_cast<std::size_t>(wall_pairs_.wall[qu]);
      ContactView c;
      c.wall = true;
      c.i = discs.id[i];
      c.j = walls[wi].id;
      const ContactParams& cp = wall_params(wi, i);
      c.fn = ContactLaw::normal_force(cp, wov_[qu], discs.radius[i]);
      c.fs = ContactLaw::shear_force(cp, history_at(wall_hist_, qu).data());
      c.fx = -wfx_[qu];
      c.fy = -wfy_[qu];
      c.cx = wcx_[qu];
      c.cy = wcy_[qu];
      c.xi = discs.x[i];
      c.yi = discs.y[i];
      c.xj = c.cx;
      c.yj = c.cy;
      out.push_back(c);
    }
  }
  return out;
}

std::vector<ContactView> World::bond_contacts() const {
  std::vector<ContactView> out;
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (bonds.state[b]) continue;
    const std::size_t ia = static_cast<std::size_t>(bond_ia_[b]);
    const std::size_t ib = static_cast<std::size_t>(bond_ib_[b]);
    double dx = discs.x[ib] - discs.x[ia], dy = discs.y[ib] - discs.y[ia];
    if (cell.any()) cell.shorten(dx, dy);
    const double d = std::sqrt(dx * dx + dy * dy);
    const double a = discs.radius[ia] - 0.5 * (discs.radius[ia] + discs.radius[ib] - d);
    ContactView c;
    c.i = discs.id[ia];
    c.j = discs.id[ib];
    c.fn = bonds.fn[b];
    c.fs = bonds.fs[b];
    c.fx = bfx_[b];
    c.fy = bfy_[b];
    c.xi = discs.x[ia];
    c.yi = discs.y[ia];
    c.xj = discs.x[ia] + dx;
    c.yj = discs.y[ia] + dy;
    c.cx = d > 0 ? discs.x[ia] + a * dx / d : discs.x[ia];
    c.cy = d > 0 ? discs.y[ia] + a * dy / d : discs.y[ia];
    out.push_back(c);
  }
  return out;
}

void World::report_blow_up() const {
  std::ostringstream msg;
  msg.precision(4);
  const std::size_t n = discs.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(discs.x[i]) || !std::isfinite(discs.y[i]) || !std::isfinite(discs.vx[i]) ||
        !std::isfinite(discs.vy[i]) || !std::isfinite(discs.omega[i])) {
      msg << "blow-up at step " << step_ << " (t = " << time_ << " s): disc " << discs.id[i]
          << " has a non-finite position or velocity. The time step dt = " << dt_
          << " s is probably too large for the contact stiffness (stable-step estimate "
          << dt_estimate_ << " s); use dt = \"auto\" or a smaller dt.";
      throw BlowUp(msg.str());
    }
  }
  double worst = -1.0;
  std::string who;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      const double ov = pair_ov_[pu];
      const double ratio = ov / std::min(discs.radius[i], discs.radius[j]);
      if (ratio > worst) {
        worst = ratio;
        who = "discs " + std::to_string(discs.id[i]) + " and " + std::to_string(discs.id[j]);
      }
    }
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q) {
      const std::size_t qu = static_cast<std::size_t>(q);
      if (wactive_[qu] && wov_[qu] / discs.radius[i] > worst) {
        worst = wov_[qu] / discs.radius[i];
        who = "disc " + std::to_string(discs.id[i]) + " and wall " +
              std::to_string(walls[static_cast<std::size_t>(wall_pairs_.wall[qu])].id);
      }
    }
  }
  msg << "blow-up at step " << step_ << " (t = " << time_ << " s): " << who << " overlap by "
      << worst << " of the smaller radius (limit " << settings.max_overlap_ratio
      << "). Either the time step dt = " << dt_ << " s is too large (stable-step estimate "
      << dt_estimate_ << " s) or the contact stiffness is too low for the load.";
  throw BlowUp(msg.str());
}


}  // namespace ts::dem
