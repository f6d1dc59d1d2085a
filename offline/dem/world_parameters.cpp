// World: the contact law's parameter tables (every material pair, every wall and material,
// mixed as the sub-models of contact_law.hpp declare) and the stable-step estimate, to which
// every contact sub-model and the parallel bonds contribute their stiffness.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dem/world.hpp"
#include "dem/world_detail.hpp"

namespace ts::dem {

void World::derive_parameters() {
  const std::size_t m = materials.size();
  pair_table_.assign(m * m, ContactParams{});
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      pair_table_[a * m + b] = ContactLaw::mix(materials[a], materials[b], settings.stiffness_mode);
    }
  }
  ContactLaw::to_columns(pair_table_, pair_columns_);
  wall_table_.assign(walls.size() * m, ContactParams{});
  for (std::size_t w = 0; w < walls.size(); ++w) {
    for (std::size_t a = 0; a < m; ++a) {
      wall_table_[w * m + a] = ContactLaw::mix(walls[w], materials[a], settings.stiffness_mode);
    }
  }
  optional_ = 0;
  max_damping_ratio_ = 0.0;
  auto note = [&](const ContactParams& p) {
    optional_ |= ContactLaw::optional_in_use(p);
    max_damping_ratio_ = std::max(max_damping_ratio_, ContactLaw::step_stiffness(p, 0.0).damping_ratio);
  };
  for (const auto& p : pair_table_) note(p);
  for (const auto& p : wall_table_) note(p);
}

void World::estimate_dt(bool first) {
  const std::size_t n = discs.size();
  scratch_kt_.assign(n, 0.0);
  scratch_kr_.assign(n, 0.0);
  // Each listed (potential) contact adds its sub-models' stiffness to both discs:
  // translational k, and k_lever r^2 + k_rot about the disc's centre.
  auto add = [&](std::size_t i, const StepStiffness& s) {
    scratch_kt_[i] += s.translational;
    scratch_kr_[i] += s.lever * discs.radius[i] * discs.radius[i];
    scratch_kr_[i] += s.rotational;
  };
  for (std::size_t i = 0; i < n; ++i) {
    // Pairs listed only for a disc's extra reach (SolverSettings::adaptive_skin) do not count:
    // the inertia is what the skin alone would give.
    const bool all = pairs_.beyond.size() != pairs_.size();
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      if (!all && pairs_.beyond[static_cast<std::size_t>(p)]) continue;
      const std::size_t j = static_cast<std::size_t>(pairs_.j[static_cast<std::size_t>(p)]);
      const StepStiffness s = ContactLaw::step_stiffness(pair_params(i, j), series(discs.radius[i], discs.radius[j]));
      add(i, s);
      add(j, s);
    }
    for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
      if (wall_pairs_.beyond.size() == wall_pairs_.size() && wall_pairs_.beyond[static_cast<std::size_t>(e)]) continue;
      const std::size_t w = static_cast<std::size_t>(wall_pairs_.wall[static_cast<std::size_t>(e)]);
      add(i, ContactLaw::step_stiffness(wall_params(w, i), discs.radius[i]));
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
  // Stiffest partner each material can meet, for discs with few listed neighbours (the lever
  // springs; moment springs that scale with R* are left out of this floor).
  const std::size_t m = materials.size();
  std::vector<double> kmax(m, 0.0), klever(m, 0.0);
  auto partner = [&](std::size_t a, const ContactParams& p) {
    const StepStiffness s = ContactLaw::step_stiffness(p, 0.0);
    kmax[a] = std::max(kmax[a], s.translational);
    klever[a] = std::max(klever[a], s.lever);
  };
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) partner(a, pair_table_[a * m + b]);
    for (std::size_t w = 0; w < walls.size(); ++w) partner(a, wall_table_[w * m + a]);
  }
  // A fixed scaling must stay stable as a disc gains contacts: it assumes at least a close-packed
  // ring's worth of the stiffest contact (6 in 2D).
  constexpr double kFixedScalingCoordination = 6.0;
  const double zmin = settings.mass_scaling && settings.mass_scaling_fixed
                          ? std::max<double>(kFixedScalingCoordination, settings.min_coordination)
                          : std::max(1, settings.min_coordination);
  const double z = max_damping_ratio_;
  // Dashpots lower the stable step of an oscillator by sqrt(1 + zeta^2) - zeta.
  const double damping_factor = std::sqrt(1.0 + z * z) - z;
  double dt_min = 1e300;
  double mass_change = 0.0;
  const bool scale = settings.mass_scaling && settings.mass_scaling_dt > 0.0;
  const double target = scale ? settings.mass_scaling_dt / (settings.dt_safety * damping_factor)
                              : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (discs.fixed[i] == 1 || discs.fixed[i] == kLostDisc) continue;
    const std::size_t a = static_cast<std::size_t>(discs.material[i]);
    const double r2 = discs.radius[i] * discs.radius[i];
    const double kt = std::max(scratch_kt_[i], zmin * kmax[a]);
    const double kr = std::max(scratch_kr_[i], zmin * klever[a] * r2);
    double m_in = discs.mass[i], i_in = discs.inertia[i];
    if (scale && discs.fixed[i] == 0) {
      m_in = std::max(m_in, kt * target * target);
      i_in = std::max(i_in, kr * target * target);
      if (!first && settings.track_energy) {
        // The velocities stay; the kinetic energy of the free degrees of freedom changes. The
        // ledger's kinetic energy is at the synchronous velocity v + dt/2 F/m (sync_velocity), so
        // a change of m changes it by 1/2 (m' - m) v^2 + dt^2/8 F^2 (1/m' - 1/m); F here is the
        // last pass's force, the one the coming kick replaces, close to it at a step near dt_crit.
        const std::uint8_t pm = discs.prescribed[i];
        const double m0 = 1.0 / discs.inv_mass[i], i0 = 1.0 / discs.inv_inertia[i];
        const double alpha = settings.local_damping;
        auto damped = [&](double f, double v) { return f - alpha * std::fabs(f) * detail::sign_of(v); };
        const double Fx = damped(discs.fx[i] + discs.mass[i] * settings.gravity.x + discs.ext_fx[i], discs.vx[i]);
        const double Fy = damped(discs.fy[i] + discs.mass[i] * settings.gravity.y + discs.ext_fy[i], discs.vy[i]);
        const double M = damped(discs.moment[i] + discs.ext_m[i], discs.omega[i]);
        const double h2 = dt_ * dt_ / 8.0;
        auto change = [&](double v, double f, double a0, double a1) { return 0.5 * (a1 - a0) * v * v + h2 * f * f * (1.0 / a1 - 1.0 / a0); };
        mass_change += ((pm & 1) ? 0.0 : change(discs.vx[i], Fx, m0, m_in)) + ((pm & 2) ? 0.0 : change(discs.vy[i], Fy, m0, m_in)) +
                       ((pm & 4) ? 0.0 : change(discs.omega[i], M, i0, i_in));
      }
      discs.inv_mass[i] = 1.0 / m_in;
      discs.inv_inertia[i] = 1.0 / i_in;
    }
    double dti = kt > 0.0 ? std::sqrt(m_in / kt) : 1e300;
    if (kr > 0.0) dti = std::min(dti, std::sqrt(i_in / kr));
    dt_min = std::min(dt_min, dti);
  }
  ledger_.mass_change += mass_change;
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

}  // namespace ts::dem
