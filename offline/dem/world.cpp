#include "dem/world.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "dem/clumps.hpp"
#include "dem/contact_linear.hpp"
#include "dem/contact_rolling.hpp"

namespace ts::dem {
namespace {

// sign(v) with sign(0) = 0 (PFC), branch-free: velocity signs are random, branches mispredict.
inline double sign_of(double v) {
  return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0);
}

inline std::uint64_t tag_key(std::int32_t a, std::int32_t b) {
  const std::uint64_t lo = static_cast<std::uint32_t>(std::min(a, b));
  const std::uint64_t hi = static_cast<std::uint32_t>(std::max(a, b));
  return lo << 32 | hi;
}

// 16-bit interleave for Morton order.
inline std::uint32_t spread(std::uint32_t v) {
  v &= 0xffff;
  v = (v | (v << 8)) & 0x00ff00ff;
  v = (v | (v << 4)) & 0x0f0f0f0f;
  v = (v | (v << 2)) & 0x33333333;
  v = (v | (v << 1)) & 0x55555555;
  return v;
}

// Contact state carried across neighbour-list rebuilds, keyed by the bodies' permanent tags.
struct Carried {
  double fs = 0.0, fdn = 0.0, fds = 0.0, mr = 0.0;
};
using History = std::vector<std::pair<std::uint64_t, Carried>>;

Carried lookup(const History& h, std::uint64_t key) {
  auto it = std::lower_bound(h.begin(), h.end(), key,
                             [](const auto& e, std::uint64_t k) { return e.first < k; });
  return (it != h.end() && it->first == key) ? it->second : Carried{};
}

bool by_key(const std::pair<std::uint64_t, Carried>& a, const std::pair<std::uint64_t, Carried>& b) {
  return a.first < b.first;
}

// Closest point of segment w to (px, py): parameter t in [0, 1] and squared distance.
inline void project(const Wall& w, double px, double py, double& t, double& qx, double& qy) {
  const double ex = w.p2.x - w.p1.x, ey = w.p2.y - w.p1.y;
  const double l2 = ex * ex + ey * ey;
  t = l2 > 0.0 ? ((px - w.p1.x) * ex + (py - w.p1.y) * ey) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  qx = w.p1.x + t * ex;
  qy = w.p1.y + t * ey;
}

}  // namespace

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
  derive_parameters();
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

// ---------------------------------------------------------------------------------------------
// Neighbour list maintenance

bool World::needs_rebuild() const {
  return 2.0 * max_disp_ > skin_ || max_disp_ + max_wall_disp_ > skin_;
}

void World::reorder() {
  const std::size_t n = discs.size();
  if (n < 2) return;
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300, rsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, discs.x[i]);
    xmax = std::max(xmax, discs.x[i]);
    ymin = std::min(ymin, discs.y[i]);
    ymax = std::max(ymax, discs.y[i]);
    rsum += discs.radius[i];
  }
  const double h = std::max(2.0 * rsum / static_cast<double>(n),
                            std::max(xmax - xmin, ymax - ymin) / 65535.0);
  std::vector<std::uint64_t> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto cx = static_cast<std::uint32_t>((discs.x[i] - xmin) / h);
    const auto cy = static_cast<std::uint32_t>((discs.y[i] - ymin) / h);
    code[i] = (static_cast<std::uint64_t>(spread(cx) | (spread(cy) << 1)) << 32) |
              static_cast<std::uint32_t>(discs.tag[i]);
  }
  std::vector<std::int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return code[static_cast<std::size_t>(a)] < code[static_cast<std::size_t>(b)];
  });
  discs.permute(order);
  for (std::size_t i = 0; i < n; ++i) {
    index_of_tag_[static_cast<std::size_t>(discs.tag[i])] = static_cast<std::int32_t>(i);
  }
}

void World::rebuild() {
  const std::size_t n = discs.size();
  // Keep contact history keyed by the discs' permanent tags.
  History pair_hist, wall_hist;
  for (std::size_t i = 0; i + 1 < pairs_.row_start.size(); ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const Carried c{pair_fs_[pu], pair_fdn_[pu], pair_fds_[pu], pair_mr_[pu]};
      if (c.fs == 0.0 && c.fdn == 0.0 && c.fds == 0.0 && c.mr == 0.0) continue;
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      pair_hist.emplace_back(tag_key(discs.tag[i], discs.tag[j]), c);
    }
    for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
      const std::size_t eu = static_cast<std::size_t>(e);
      const Carried c{wall_fs_[eu], wall_fdn_[eu], wall_fds_[eu], wall_mr_[eu]};
      if (c.fs == 0.0 && c.fdn == 0.0 && c.fds == 0.0 && c.mr == 0.0) continue;
      wall_hist.emplace_back(
          static_cast<std::uint64_t>(static_cast<std::uint32_t>(discs.tag[i])) << 32 |
              static_cast<std::uint32_t>(wall_pairs_.wall[eu]),
          c);
    }
  }
  std::sort(pair_hist.begin(), pair_hist.end(), by_key);
  std::sort(wall_hist.begin(), wall_hist.end(), by_key);

  if (cell.any()) {
    for (std::size_t i = 0; i < n; ++i) {
      if (discs.fixed[i] != 2) cell.wrap(discs.x[i], discs.y[i]);
    }
    for (std::size_t c = 0; c < clumps.size(); ++c) {
      cell.wrap(clumps.x[c], clumps.y[c]);
      place_members(c);
    }
  }
  if (settings.reorder_every > 0 && rebuilds_ % settings.reorder_every == 0) reorder();
  ++rebuilds_;
  index_bonds();

  search_.build(discs, walls, cell, skin_, pairs_, wall_pairs_);

  const std::size_t np = pairs_.size();
  pair_fs_.assign(np, 0.0);
  pair_fdn_.assign(np, 0.0);
  pair_fds_.assign(np, 0.0);
  pair_mr_.assign(np, 0.0);
  if (!pair_hist.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
        const std::size_t pu = static_cast<std::size_t>(p);
        const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
        const Carried c = lookup(pair_hist, tag_key(discs.tag[i], discs.tag[j]));
        pair_fs_[pu] = c.fs;
        pair_fdn_[pu] = c.fdn;
        pair_fds_[pu] = c.fds;
        pair_mr_[pu] = c.mr;
      }
    }
  }
  const std::size_t nw = wall_pairs_.size();
  wall_fs_.assign(nw, 0.0);
  wall_fdn_.assign(nw, 0.0);
  wall_fds_.assign(nw, 0.0);
  wall_mr_.assign(nw, 0.0);
  if (!wall_hist.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
        const std::size_t eu = static_cast<std::size_t>(e);
        const Carried c = lookup(
            wall_hist,
            static_cast<std::uint64_t>(static_cast<std::uint32_t>(discs.tag[i])) << 32 |
                static_cast<std::uint32_t>(wall_pairs_.wall[eu]));
        wall_fs_[eu] = c.fs;
        wall_fdn_[eu] = c.fdn;
        wall_fds_[eu] = c.fds;
        wall_mr_[eu] = c.mr;
      }
    }
  }
  // First disc of each pair, and the pairs grouped by their second disc for the gather.
  pair_i_.resize(np);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      pair_i_[static_cast<std::size_t>(p)] = static_cast<std::int32_t>(i);
    }
  }
  rev_start_.assign(n + 1, 0);
  for (std::size_t p = 0; p < np; ++p) ++rev_start_[static_cast<std::size_t>(pairs_.j[p]) + 1];
  std::partial_sum(rev_start_.begin(), rev_start_.end(), rev_start_.begin());
  rev_pair_.resize(np);
  {
    std::vector<std::int32_t> fill(rev_start_.begin(), rev_start_.end() - 1);
    for (std::size_t p = 0; p < np; ++p) {
      rev_pair_[static_cast<std::size_t>(fill[static_cast<std::size_t>(pairs_.j[p])]++)] =
          static_cast<std::int32_t>(p);
    }
  }
  out_fx_.assign(np, 0.0);
  out_fy_.assign(np, 0.0);
  out_mi_.assign(np, 0.0);
  out_mj_.assign(np, 0.0);
  wall_disc_.resize(nw);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
      wall_disc_[static_cast<std::size_t>(e)] = static_cast<std::int32_t>(i);
    }
  }
  for (auto* v : {&wfx_, &wfy_, &wmd_, &wcx_, &wcy_, &wxi_, &wov_, &wpow_}) v->assign(nw, 0.0);
  wactive_.assign(nw, 0);

  for (std::size_t i = 0; i < n; ++i) {
    discs.x_build[i] = discs.x[i];
    discs.y_build[i] = discs.y[i];
  }
  for (Wall& w : walls) {
    w.p1_build = w.p1;
    w.p2_build = w.p2;
  }
  max_disp_ = 0.0;
  max_wall_disp_ = 0.0;
  // Automatic: one thread for a small world (a step of a few hundred discs costs less than
  // waking a second thread every step), the OpenMP default from kAutoThreadsMinDiscs on.
  set_threads(settings.threads > 0 ? settings.threads : (n < kAutoThreadsMinDiscs ? 1 : omp_get_max_threads()));
  if (initialized_ && settings.dt <= 0.0) estimate_dt(false);
}

void World::set_threads(int threads) {
  threads_ = std::max(1, threads);
  // Same size: keep the storage (this runs inside the step's parallel region at rebuilds).
  if (acc_.size() != static_cast<std::size_t>(threads_)) {
    acc_.assign(static_cast<std::size_t>(threads_), ThreadAcc{});
  }
}

// ---------------------------------------------------------------------------------------------
// Forces

// One pass over the listed pairs, branch-free so it vectorizes: each pair's force is computed
// once and written to per-pair outputs; compute_forces() gathers them per disc.
template <bool Periodic, bool Dashpot, bool Energy, bool SingleMaterial, bool Rolling>
void World::pair_forces(std::size_t begin, std::size_t end, ThreadAcc& acc) {
  const double* __restrict x = discs.x.data();
  const double* __restrict y = discs.y.data();
  const double* __restrict vx = discs.vx.data();
  const double* __restrict vy = discs.vy.data();
  const double* __restrict w = discs.omega.data();
  const double* __restrict r = discs.radius.data();
  const double* __restrict inv_m = discs.inv_mass.data();
  const std::uint8_t* __restrict fixed = discs.fixed.data();
  const std::int32_t* __restrict mat = discs.material.data();
  const std::int32_t* __restrict ii = pair_i_.data();
  const std::int32_t* __restrict jj = pairs_.j.data();
  const std::uint8_t* __restrict img = pairs_.image.data();
  double* __restrict fs = pair_fs_.data();
  double* __restrict fdn = pair_fdn_.data();
  double* __restrict fds = pair_fds_.data();
  double* __restrict mrs = pair_mr_.data();
  double* __restrict ofx = out_fx_.data();
  double* __restrict ofy = out_fy_.data();
  double* __restrict omi = out_mi_.data();
  double* __restrict omj = out_mj_.data();
  const ContactParams* __restrict table = pair_table_.data();
  const std::size_t n_mat = materials.size();
  const double kn0 = pair_table_[0].kn, ks0 = pair_table_[0].ks, mu0 = pair_table_[0].friction;
  const double zn0 = pair_table_[0].normal_damping_ratio, zs0 = pair_table_[0].shear_damping_ratio;
  const double mur0 = pair_table_[0].rolling_friction, cr0 = pair_table_[0].rolling_stiffness;
  const double dt = increment_dt_;
  const double* __restrict sx = shift_x_;
  const double* __restrict sy = shift_y_;
  const double limit = settings.max_overlap_ratio;
  double friction = 0.0, viscous = 0.0, rolling = 0.0;
  std::int64_t contacts = 0, excess = 0;

#pragma omp simd reduction(+ : friction, viscous, rolling, contacts, excess)
  for (std::size_t p = begin; p < end; ++p) {
    const std::size_t i = static_cast<std::size_t>(ii[p]);
    const std::size_t j = static_cast<std::size_t>(jj[p]);
    double dx = x[j] - x[i], dy = y[j] - y[i];
    if constexpr (Periodic) {
      dx += sx[img[p]];
      dy += sy[img[p]];
    }
    const double ri = r[i], rj = r[j];
    const double rsum = ri + rj;
    const double d2 = dx * dx + dy * dy;
    const bool active = d2 < rsum * rsum;
    // Coincident centres (d = 0) get n = (0, 0): no force direction, and the overlap check
    // reports the pair as a blow-up.
    const double d = std::sqrt(d2);
    const double inv_d = 1.0 / std::max(d, 1e-300);
    const double nx = dx * inv_d;
    const double ny = dy * inv_d;
    const double overlap = active ? rsum - d : 0.0;
    const double ai = ri - 0.5 * overlap, aj = rj - 0.5 * overlap;
    const double rvx = vx[j] - vx[i], rvy = vy[j] - vy[i];
    const double vn = rvx * nx + rvy * ny;
    const double vs = -rvx * ny + rvy * nx - (aj * w[j] + ai * w[i]);
    const std::size_t k = SingleMaterial ? 0
                                         : static_cast<std::size_t>(mat[i]) * n_mat +
                                               static_cast<std::size_t>(mat[j]);
    const double kn = SingleMaterial ? kn0 : table[k].kn;
    const double ks = SingleMaterial ? ks0 : table[k].ks;
    const double mu = SingleMaterial ? mu0 : table[k].friction;
    double cn = 0.0, cs = 0.0;
    double fdn_p = 0.0, fds_p = 0.0;
    if constexpr (Dashpot) {
      const double zn = SingleMaterial ? zn0 : table[k].normal_damping_ratio;
      const double zs = SingleMaterial ? zs0 : table[k].shear_damping_ratio;
      const double inv_sum = (fixed[i] == 1 ? 0.0 : inv_m[i]) + (fixed[j] == 1 ? 0.0 : inv_m[j]);
      const double root_mstar = inv_sum > 0.0 ? std::sqrt(1.0 / inv_sum) : 0.0;
      cn = 2.0 * zn * std::sqrt(kn) * root_mstar;
      cs = 2.0 * zs * std::sqrt(ks) * root_mstar;
      fdn_p = fdn[p];
      fds_p = fds[p];
    }
    double fs_p = fs[p];
    double push, shear, slip_work, viscous_work;
    LinearLaw::linear_contact(kn, ks, mu, cn, cs, active, overlap, vn, vs, dt, fs_p, fdn_p, fds_p,
                              push, shear, slip_work, viscous_work);
    fs[p] = fs_p;
    if constexpr (Dashpot) {
      fdn[p] = fdn_p;
      fds[p] = fds_p;
    }
    double mr = 0.0;  // rolling moment on the second disc (-mr on the first)
    if constexpr (Rolling) {
      const double mur = SingleMaterial ? mur0 : table[k].rolling_friction;
      const double cr = SingleMaterial ? cr0 : table[k].rolling_stiffness;
      const double reff = ri * rj / rsum;
      mr = mrs[p];
      const double work = RollingLaw::apply(RollingLaw::stiffness(cr, kn, mur, reff), mur, reff, active,
                                            active ? kn * overlap : 0.0, w[j] - w[i], dt, mr);
      mrs[p] = mr;
      if constexpr (Energy) rolling += work;
    }
    ofx[p] = push * nx - shear * ny;
    ofy[p] = push * ny + shear * nx;
    omi[p] = -ai * shear - mr;
    omj[p] = -aj * shear + mr;
    contacts += active ? 1 : 0;
    excess += overlap > limit * std::min(ri, rj) ? 1 : 0;
    if constexpr (Energy) {
      friction += slip_work;
      viscous += viscous_work;
    }
  }
  acc.friction += friction;
  acc.viscous += viscous;
  acc.rolling += rolling;
  if (excess > 0) acc.max_overlap = std::max(acc.max_overlap, 2.0 * limit);
  acc.contacts += contacts;
}

// Disc-wall entries (the wall is the first body, the disc the second).
template <bool Dashpot, bool Energy>
void World::wall_forces(std::size_t begin, std::size_t end, ThreadAcc& acc) {
  const double dt = increment_dt_;
  double friction = 0.0, viscous = 0.0, max_overlap = 0.0, rolling = 0.0;
  std::int64_t wall_contacts = 0;
  for (std::size_t e = begin; e < end; ++e) {
    const std::size_t i = static_cast<std::size_t>(wall_disc_[e]);
    const std::size_t wi_idx = static_cast<std::size_t>(wall_pairs_.wall[e]);
    const Wall& W = walls[wi_idx];
    const double xi = discs.x[i], yi = discs.y[i], ri = discs.radius[i];
    const double vxi = discs.vx[i], vyi = discs.vy[i], wi = discs.omega[i];
    double t, qx, qy;
    project(W, xi, yi, t, qx, qy);
    const double dx = xi - qx, dy = yi - qy;
    const double d2 = dx * dx + dy * dy;
    bool active = d2 < ri * ri;
    if (active && (t <= 0.0 || t >= 1.0)) {
      // Vertex contact: only through the owning wall, and not when the disc touches the
      // interior of another wall sharing the vertex.
      const bool at1 = t <= 0.0;
      active = at1 ? W.owns_p1 : W.owns_p2;
      const std::int32_t vid = at1 ? W.vertex1 : W.vertex2;
      for (std::int32_t e2 = wall_pairs_.row_start[i];
           active && e2 < wall_pairs_.row_start[i + 1]; ++e2) {
        if (static_cast<std::size_t>(e2) == e) continue;
        const Wall& U = walls[static_cast<std::size_t>(wall_pairs_.wall[static_cast<std::size_t>(e2)])];
        if (U.vertex1 != vid && U.vertex2 != vid) continue;
        double t2, q2x, q2y;
        project(U, xi, yi, t2, q2x, q2y);
        const double ux = xi - q2x, uy = yi - q2y;
        if (t2 > 0.0 && t2 < 1.0 && ux * ux + uy * uy < ri * ri) active = false;
      }
    }
    const double d = std::sqrt(d2);
    double nx, ny;
    if (d > 0.0) {
      nx = dx / d;
      ny = dy / d;
    } else {
      const double ex = W.p2.x - W.p1.x, ey = W.p2.y - W.p1.y, l = std::hypot(ex, ey);
      nx = -ey / l;
      ny = ex / l;
    }
    const double overlap = active ? ri - d : 0.0;
    const double a = ri - 0.5 * overlap;
    const double vwx = (1.0 - t) * W.v1.x + t * W.v2.x;
    const double vwy = (1.0 - t) * W.v1.y + t * W.v2.y;
    const double rvx = vxi - vwx, rvy = vyi - vwy;
    const double vn = rvx * nx + rvy * ny;
    const double vs = -rvx * ny + rvy * nx - a * wi;
    const ContactParams& cp = wall_params(wi_idx, i);
    double cn = 0.0, cs = 0.0;
    if constexpr (Dashpot) {
      const double inv_mi = discs.fixed[i] == 1 ? 0.0 : discs.inv_mass[i];
      const double mstar = inv_mi > 0.0 ? 1.0 / inv_mi : 0.0;
      cn = dashpot(cp.normal_damping_ratio, cp.kn, mstar);
      cs = dashpot(cp.shear_damping_ratio, cp.ks, mstar);
    }
    const LinearLaw law{cp.kn, cp.ks, cp.friction, cn, cs};
    const LinearLaw::Result res =
        law.apply(active, overlap, vn, vs, dt, wall_fs_[e], wall_fdn_[e], wall_fds_[e]);
    const double Fx = res.fn * nx - res.ft * ny;  // force on the disc
    const double Fy = res.fn * ny + res.ft * nx;
    double mr = 0.0;  // rolling moment on the disc (the wall does not spin)
    if (cp.rolling_friction > 0.0) {
      mr = wall_mr_[e];
      const double work = RollingLaw::apply(RollingLaw::stiffness(cp.rolling_stiffness, cp.kn, cp.rolling_friction, ri),
                                            cp.rolling_friction, ri, active, active ? cp.kn * overlap : 0.0, wi, dt, mr);
      wall_mr_[e] = mr;
      if constexpr (Energy) rolling += work;
    }
    wfx_[e] = -Fx;
    wfy_[e] = -Fy;
    wmd_[e] = -a * res.ft + mr;
    wcx_[e] = xi - a * nx;
    wcy_[e] = yi - a * ny;
    wxi_[e] = t;
    wov_[e] = overlap;
    wactive_[e] = active ? 1 : 0;
    wpow_[e] = Fx * vwx + Fy * vwy;  // power the wall delivers to the disc
    if (active) {
      ++wall_contacts;
      max_overlap = std::max(max_overlap, overlap / ri);
    }
    if constexpr (Energy) {
      friction += res.slip_work;
      viscous += res.viscous_work;
    }
  }
  acc.friction += friction;
  acc.viscous += viscous;
  acc.rolling += rolling;
  acc.max_overlap = std::max(acc.max_overlap, max_overlap);
  acc.wall_contacts += wall_contacts;
}

void World::index_bonds() {
  const std::size_t n = discs.size(), nb = bonds.size();
  bond_ia_.resize(nb);
  bond_ib_.resize(nb);
  bond_row_.assign(n + 1, 0);
  for (std::size_t b = 0; b < nb; ++b) {
    bond_ia_[b] = index_of_tag_[static_cast<std::size_t>(bonds.tag_a[b])];
    bond_ib_[b] = index_of_tag_[static_cast<std::size_t>(bonds.tag_b[b])];
    if (bonds.state[b]) continue;
    ++bond_row_[static_cast<std::size_t>(bond_ia_[b]) + 1];
    ++bond_row_[static_cast<std::size_t>(bond_ib_[b]) + 1];
  }
  std::partial_sum(bond_row_.begin(), bond_row_.end(), bond_row_.begin());
  bond_entry_.resize(static_cast<std::size_t>(bond_row_.back()));
  std::vector<std::int32_t> fill(bond_row_.begin(), bond_row_.end() - 1);
  for (std::size_t b = 0; b < nb; ++b) {
    if (bonds.state[b]) continue;
    const auto code = static_cast<std::int32_t>(2 * b);
    bond_entry_[static_cast<std::size_t>(fill[static_cast<std::size_t>(bond_ia_[b])]++)] = code;
    bond_entry_[static_cast<std::size_t>(fill[static_cast<std::size_t>(bond_ib_[b])]++)] = code + 1;
  }
  bfx_.resize(nb);
  bfy_.resize(nb);
  bma_.resize(nb);
  bmb_.resize(nb);
  bond_flag_.resize(nb);
  bond_tan_phi_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    bond_tan_phi_[b] = bonds.friction_deg[b] > 0.0 ? std::tan(bonds.friction_deg[b] * M_PI / 180.0)
                                                   : 0.0;
  }
}

// Parallel bonds (bonds.hpp): incremental forces, edge stresses, breakage.
// Written without branches (alive and breaking are masks) so the loop vectorizes; the few
// bonds that break are collected in a second, scalar pass over a flag array.
template <bool Energy>
void World::bond_forces(std::size_t begin, std::size_t end, ThreadAcc& acc) {
  const double dt = increment_dt_;
  const double* __restrict x = discs.x.data();
  const double* __restrict y = discs.y.data();
  const double* __restrict vx = discs.vx.data();
  const double* __restrict vy = discs.vy.data();
  const double* __restrict w = discs.omega.data();
  const double* __restrict r = discs.radius.data();
  const std::int32_t* __restrict ia_of = bond_ia_.data();
  const std::int32_t* __restrict ib_of = bond_ib_.data();
  const double* __restrict kn = bonds.kn.data();
  const double* __restrict ks = bonds.ks.data();
  const double* __restrict area = bonds.area.data();
  const double* __restrict inertia = bonds.inertia.data();
  const double* __restrict radius = bonds.radius.data();
  const double* __restrict sigma_c = bonds.tensile_strength.data();
  const double* __restrict tau_c = bonds.shear_strength.data();
  const double* __restrict tan_phi = bond_tan_phi_.data();
  double* __restrict bfn = bonds.fn.data();
  double* __restrict bfs = bonds.fs.data();
  double* __restrict bm = bonds.moment.data();
  std::uint8_t* __restrict state = bonds.state.data();
  std::uint8_t* __restrict flag = bond_flag_.data();
  double* __restrict ofx = bfx_.data();
  double* __restrict ofy = bfy_.data();
  double* __restrict oma = bma_.data();
  double* __restrict omb = bmb_.data();
  const bool px = cell.px, py = cell.py;
  const double lx = px ? cell.lx() : 0.0, ly = py ? cell.ly() : 0.0;
  const double inv_lx = px ? 1.0 / lx : 0.0, inv_ly = py ? 1.0 / ly : 0.0;
  double released = 0.0;
  std::int64_t breaks = 0;
#pragma omp simd reduction(+ : released, breaks)
  for (std::size_t b = begin; b < end; ++b) {
    const bool alive = state[b] == 0;
    const std::size_t ia = static_cast<std::size_t>(ia_of[b]);
    const std::size_t ib = static_cast<std::size_t>(ib_of[b]);
    double dx = x[ib] - x[ia], dy = y[ib] - y[ia];
    dx -= lx * std::nearbyint(dx * inv_lx);  // minimum image (no-op without a periodic cell)
    dy -= ly * std::nearbyint(dy * inv_ly);
    const double d = std::sqrt(dx * dx + dy * dy);
    const double inv_d = 1.0 / std::max(d, 1e-300);
    const double nx = dx * inv_d, ny = dy * inv_d;
    const double gap_overlap = r[ia] + r[ib] - d;
    const double aa = r[ia] - 0.5 * gap_overlap, ab = r[ib] - 0.5 * gap_overlap;
    const double rvx = vx[ib] - vx[ia], rvy = vy[ib] - vy[ia];
    const double vn = rvx * nx + rvy * ny;  // separating > 0
    const double vs = -rvx * ny + rvy * nx - (ab * w[ib] + aa * w[ia]);
    const double A = area[b], I = inertia[b];
    const double knA = kn[b] * A, ksA = ks[b] * A, knI = kn[b] * I;
    const double fn = alive ? bfn[b] + knA * vn * dt : bfn[b];
    const double fs = alive ? bfs[b] - ksA * vs * dt : bfs[b];
    const double m = alive ? bm[b] - knI * (w[ib] - w[ia]) * dt : bm[b];
    bfn[b] = fn;
    bfs[b] = fs;
    bm[b] = m;
    // sigma >= sigma_c  <=>  Fn + |M| R A / I >= sigma_c A;  tau >= tau_c  <=>
    // |Fs| >= max(0, tau_c A - Fn tan(phi)) (tan(phi) = 0: constant shear strength).
    const bool tension = fn + std::fabs(m) * radius[b] * A / I >= sigma_c[b] * A;
    const bool shear = std::fabs(fs) >= std::max(0.0, tau_c[b] * A - fn * tan_phi[b]);
    const bool breaking = alive && (tension || shear);
    const bool carries = alive && !breaking;
    state[b] = breaking ? static_cast<std::uint8_t>(tension ? 1 : 2) : state[b];
    flag[b] = breaking ? 1 : 0;
    breaks += breaking ? 1 : 0;
    if constexpr (Energy) {
      const double stored = fn * fn / (2.0 * knA) + (ksA > 0.0 ? fs * fs / (2.0 * ksA) : 0.0) +
                            m * m / (2.0 * knI);
      released += breaking ? stored : 0.0;
    }
    // Force on B: -Fn n + Fs s (tension pulls B back towards A).
    ofx[b] = carries ? -fn * nx - fs * ny : 0.0;
    ofy[b] = carries ? -fn * ny + fs * nx : 0.0;
    omb[b] = carries ? -ab * fs + m : 0.0;
    oma[b] = carries ? -aa * fs - m : 0.0;
  }
  if (breaks > 0) {
    for (std::size_t b = begin; b < end; ++b) {
      if (flag[b]) acc.broken.push_back(static_cast<std::int32_t>(b));
    }
  }
  acc.bond_break += released;
}

// The parallel part of the force pass, run by thread t of T inside a parallel region: pair and
// wall kernels on a 1/T share each, a barrier, then the gather for a 1/T share of the discs.
void World::force_part(std::size_t t, std::size_t T) {
  using PairKernel = void (World::*)(std::size_t, std::size_t, ThreadAcc&);
#define TS_PAIR(P, D, E, S) &World::pair_forces<P, D, E, S, false>, &World::pair_forces<P, D, E, S, true>
  // Index: 16 periodic + 8 dashpot + 4 energy + 2 single material + 1 rolling.
  static constexpr PairKernel pair_kernels[32] = {
      TS_PAIR(false, false, false, false), TS_PAIR(false, false, false, true), TS_PAIR(false, false, true, false),
      TS_PAIR(false, false, true, true),   TS_PAIR(false, true, false, false), TS_PAIR(false, true, false, true),
      TS_PAIR(false, true, true, false),   TS_PAIR(false, true, true, true),   TS_PAIR(true, false, false, false),
      TS_PAIR(true, false, false, true),   TS_PAIR(true, false, true, false),  TS_PAIR(true, false, true, true),
      TS_PAIR(true, true, false, false),   TS_PAIR(true, true, false, true),   TS_PAIR(true, true, true, false),
      TS_PAIR(true, true, true, true)};
#undef TS_PAIR
  static constexpr PairKernel wall_kernels[4] = {
      &World::wall_forces<false, false>, &World::wall_forces<false, true>,
      &World::wall_forces<true, false>, &World::wall_forces<true, true>};
  const int energy = settings.track_energy ? 1 : 0;
  const PairKernel pair_kernel = pair_kernels[(cell.any() ? 16 : 0) + (any_dashpot_ ? 8 : 0) + 4 * energy +
                                             (materials.size() == 1 ? 2 : 0) + (any_rolling_ ? 1 : 0)];
  const PairKernel wall_kernel = wall_kernels[(any_dashpot_ ? 2 : 0) + energy];
  const std::size_t n = discs.size();
  const std::size_t np = pairs_.size(), nw = wall_pairs_.size();
  double* __restrict fx = discs.fx.data();
  double* __restrict fy = discs.fy.data();
  double* __restrict mz = discs.moment.data();
  const std::int32_t* __restrict row = pairs_.row_start.data();
  const std::int32_t* __restrict rev = rev_start_.data();
  const std::int32_t* __restrict rev_pair = rev_pair_.data();
  const std::int32_t* __restrict wrow = wall_pairs_.row_start.data();
  const double* __restrict ofx = out_fx_.data();
  const double* __restrict ofy = out_fy_.data();
  const double* __restrict omi = out_mi_.data();
  const double* __restrict omj = out_mj_.data();
  const double* __restrict wfx = wfx_.data();
  const double* __restrict wfy = wfy_.data();
  const double* __restrict wmd = wmd_.data();
  ThreadAcc& acc = acc_[t];
  acc.friction = acc.viscous = acc.max_overlap = acc.rolling = 0.0;
  acc.contacts = acc.wall_contacts = 0;
  acc.bond_break = 0.0;
  (this->*pair_kernel)(np * t / T, np * (t + 1) / T, acc);
  if (nw > 0) (this->*wall_kernel)(nw * t / T, nw * (t + 1) / T, acc);
  const std::size_t nb = bonds.size();
  if (nb > 0) {
    settings.track_energy ? bond_forces<true>(nb * t / T, nb * (t + 1) / T, acc)
                          : bond_forces<false>(nb * t / T, nb * (t + 1) / T, acc);
  }
#pragma omp barrier
  for (std::size_t k = n * t / T; k < n * (t + 1) / T; ++k) {
    double sx = 0.0, sy = 0.0, sm = 0.0;
    for (std::int32_t p = row[k]; p < row[k + 1]; ++p) {  // k is the first disc: -F
      sx -= ofx[p];
      sy -= ofy[p];
      sm += omi[p];
    }
    for (std::int32_t q = rev[k]; q < rev[k + 1]; ++q) {  // k is the second disc: +F
      const std::int32_t p = rev_pair[q];
      sx += ofx[p];
      sy += ofy[p];
      sm += omj[p];
    }
    for (std::int32_t e = wrow[k]; e < wrow[k + 1]; ++e) {
      sx -= wfx[e];
      sy -= wfy[e];
      sm += wmd[e];
    }
    for (std::int32_t q = bond_row_[k]; q < bond_row_[k + 1]; ++q) {
      const std::int32_t code = bond_entry_[static_cast<std::size_t>(q)];
      const std::size_t b = static_cast<std::size_t>(code >> 1);
      if (code & 1) {  // k is end B
        sx += bfx_[b];
        sy += bfy_[b];
        sm += bmb_[b];
      } else {
        sx -= bfx_[b];
        sy -= bfy_[b];
        sm += bma_[b];
      }
    }
    fx[k] = sx;
    fy[k] = sy;
    mz[k] = sm;
  }
}

void World::compute_forces() {
  increment_dt_ = 0.0;
#pragma omp parallel num_threads(threads_)
  force_part(static_cast<std::size_t>(omp_get_thread_num()),
             static_cast<std::size_t>(omp_get_num_threads()));
  finish_forces();
}

// Serial part after the force pass: totals, wall resultants, blow-up check.
void World::finish_forces() {
  const std::size_t nw = wall_pairs_.size();
  // Bond breaks of this pass, in bond order whatever the thread count.
  std::vector<std::int32_t> broken;
  for (ThreadAcc& a : acc_) {
    broken.insert(broken.end(), a.broken.begin(), a.broken.end());
    a.broken.clear();
    if (settings.track_energy) ledger_.bond_break += a.bond_break;
  }
  if (!broken.empty()) {
    std::sort(broken.begin(), broken.end());
    for (std::int32_t bi : broken) {
      const std::size_t b = static_cast<std::size_t>(bi);
      const std::size_t ia = static_cast<std::size_t>(bond_ia_[b]);
      const std::size_t ib = static_cast<std::size_t>(bond_ib_[b]);
      BondEvent ev;
      ev.step = step_;
      ev.time = time_;
      ev.disc_a = discs.id[ia];
      ev.disc_b = discs.id[ib];
      ev.mode = static_cast<BondBreak>(bonds.state[b]);
      const double wa = discs.radius[ib] / (discs.radius[ia] + discs.radius[ib]);
      ev.x = wa * discs.x[ia] + (1.0 - wa) * discs.x[ib];
      ev.y = wa * discs.y[ia] + (1.0 - wa) * discs.y[ib];
      ev.grain = bonds.grain[b];
      ev.sigma = bonds.fn[b] / bonds.area[b] +
                 std::fabs(bonds.moment[b]) * bonds.radius[b] / bonds.inertia[b];
      ev.tau = std::fabs(bonds.fs[b]) / bonds.area[b];
      ev.fn = bonds.fn[b];
      ev.fs = bonds.fs[b];
      ev.moment = bonds.moment[b];
      const double bending = std::fabs(bonds.moment[b]) * bonds.radius[b] / bonds.inertia[b];
      ev.bending_share = ev.sigma > 0.0 ? std::min(1.0, bending / ev.sigma) : 0.0;
      bond_events.push_back(ev);
    }
    index_bonds();
  }
  double max_overlap = 0.0;
  contacts_ = 0;
  wall_contacts_ = 0;
  for (const ThreadAcc& a : acc_) {
    if (settings.track_energy) {
      ledger_.friction += a.friction;
      ledger_.rolling += a.rolling;
      ledger_.viscous += a.viscous;
    }
    max_overlap = std::max(max_overlap, a.max_overlap);
    contacts_ += static_cast<std::size_t>(a.contacts);
    wall_contacts_ += static_cast<std::size_t>(a.wall_contacts);
  }
  // Wall resultants, moments about the midpoints, and the split onto end points.
  wall_power_ = 0.0;
  if (!walls.empty()) {
    for (Wall& W : walls) {
      W.force = {};
      W.force_p1 = {};
      W.force_p2 = {};
      W.moment = 0.0;
      W.contacts = 0;
    }
    for (std::size_t e = 0; e < nw; ++e) {
      if (!wactive_[e]) continue;
      Wall& W = walls[static_cast<std::size_t>(wall_pairs_.wall[e])];
      const Vec2 f{wfx_[e], wfy_[e]};
      const double t = wxi_[e];
      const Vec2 mid = 0.5 * (W.p1 + W.p2);
      W.force = W.force + f;
      W.force_p1 = W.force_p1 + (1.0 - t) * f;
      W.force_p2 = W.force_p2 + t * f;
      W.moment += cross(Vec2{wcx_[e], wcy_[e]} - mid, f);
      ++W.contacts;
      wall_power_ += wpow_[e];
    }
  }
  if (max_overlap > settings.max_overlap_ratio) report_blow_up();
}

// ---------------------------------------------------------------------------------------------
// Integration

// Leapfrog over discs [begin, end). A member function with local restrict pointers and
// constants, called inside the parallel region: a loop written directly under `omp parallel for`
// sees its captures through a shared struct and reloads them after every store.
template <bool Energy, bool First>
void World::integrate_range(std::size_t begin, std::size_t end, ThreadAcc& acc) {
  constexpr bool energy = Energy;
  constexpr bool first = First;
  const double dt = dt_;
  const double h = First ? 0.5 * dt : dt;  // velocity-Verlet start from v^0
  const double half_dt = 0.5 * dt;
  const double gx = settings.gravity.x, gy = settings.gravity.y;
  const double alpha = settings.local_damping;
  double* __restrict x = discs.x.data();
  double* __restrict y = discs.y.data();
  double* __restrict vx = discs.vx.data();
  double* __restrict vy = discs.vy.data();
  double* __restrict w = discs.omega.data();
  double* __restrict th = discs.theta.data();
  const double* __restrict fx = discs.fx.data();
  const double* __restrict fy = discs.fy.data();
  const double* __restrict mz = discs.moment.data();
  const double* __restrict mass = discs.mass.data();
  const double* __restrict inv_m = discs.inv_mass.data();
  const double* __restrict inv_i = discs.inv_inertia.data();
  const std::uint8_t* __restrict fixed = discs.fixed.data();
  const std::uint8_t* __restrict presc_dof = discs.prescribed.data();
  const double* __restrict xb = discs.x_build.data();
  const double* __restrict yb = discs.y_build.data();
  const double* __restrict ex = discs.ext_fx.data();
  const double* __restrict ey = discs.ext_fy.data();
  const double* __restrict em = discs.ext_m.data();
  double local = 0.0, gravity = 0.0, boundary = 0.0, max_d2 = 0.0;
  std::int64_t bad = 0;
  // Branch-free so it vectorizes: a prescribed degree of freedom (a fixed disc's, or one a
  // velocity drive sets) has zero acceleration and its reaction does boundary work. Clump
  // members (fixed = 2) neither accelerate nor move here: integrate_clumps moves them with their
  // body, after taking the body's moment about the centroid from the members' positions at the
  // step's start (the positions the forces were computed at).
#pragma omp simd reduction(+ : local, gravity, boundary, bad) reduction(max : max_d2)
  for (std::size_t i = begin; i < end; ++i) {
    const double is_free = fixed[i] == 0 ? 1.0 : 0.0;
    const double is_fixed = fixed[i] == 1 ? 1.0 : 0.0;
    const double moves = fixed[i] == 2 ? 0.0 : 1.0;
    const std::uint8_t pm = presc_dof[i];
    const double free_x = is_free * ((pm & 1) ? 0.0 : 1.0);
    const double free_y = is_free * ((pm & 2) ? 0.0 : 1.0);
    const double free_w = is_free * ((pm & 4) ? 0.0 : 1.0);
    const double presc_x = is_fixed + is_free - free_x;
    const double presc_y = is_fixed + is_free - free_y;
    const double presc_w = is_fixed + is_free - free_w;
    const double Fx = fx[i] + mass[i] * gx + ex[i];
    const double Fy = fy[i] + mass[i] * gy + ey[i];
    const double M = mz[i] + em[i];
    // Local non-viscous damping (Cundall 1987; PFC): -alpha |F| sign(v) per component.
    const double Fdx = -alpha * std::fabs(Fx) * sign_of(vx[i]);
    const double Fdy = -alpha * std::fabs(Fy) * sign_of(vy[i]);
    const double Fdm = -alpha * std::fabs(M) * sign_of(w[i]);
    const double ax = free_x * (Fx + Fdx) * inv_m[i];
    const double ay = free_y * (Fy + Fdy) * inv_m[i];
    const double aw = free_w * (M + Fdm) * inv_i[i];
    if constexpr (energy) {
      const double sx = first ? vx[i] : vx[i] + half_dt * ax;
      const double sy = first ? vy[i] : vy[i] + half_dt * ay;
      const double sw = first ? w[i] : w[i] + half_dt * aw;
      local -= dt * (free_x * Fdx * sx + free_y * Fdy * sy + free_w * Fdm * sw);
      // Work by prescribed degrees of freedom (minus the work of their reactions) and by
      // external loads on free ones.
      boundary -= dt * (presc_x * fx[i] * vx[i] + presc_y * fy[i] * vy[i] + presc_w * mz[i] * w[i]);
    }
    const double nvx = vx[i] + h * ax, nvy = vy[i] + h * ay, nw = w[i] + h * aw;
    vx[i] = nvx;
    vy[i] = nvy;
    w[i] = nw;
    // Gravity and external loads work over the step's displacement dt v^{n+1/2} (exact for a
    // constant force, as leapfrog's kinetic energy is).
    if constexpr (energy) {
      gravity += dt * mass[i] * (free_x * gx * nvx + free_y * gy * nvy);
      boundary += dt * (free_x * ex[i] * nvx + free_y * ey[i] * nvy + free_w * em[i] * nw);
    }
    const double nx = x[i] + moves * dt * nvx, ny = y[i] + moves * dt * nvy;
    x[i] = nx;
    y[i] = ny;
    th[i] += moves * dt * nw;
    const double ddx = nx - xb[i], ddy = ny - yb[i];
    const double d2 = ddx * ddx + ddy * ddy;
    max_d2 = std::max(max_d2, d2);
    bad += (d2 < 1e300 && std::fabs(nvx + nvy + nw) < 1e300) ? 0 : 1;
  }
  acc.local += local;
  acc.gravity += gravity;
  acc.boundary += boundary;
  acc.max_disp2 = std::max(acc.max_disp2, max_d2);
  acc.bad = acc.bad || bad > 0;
}

void World::integrate_part(std::size_t t, std::size_t T) {
  const std::size_t n = discs.size();
  const std::size_t b = n * t / T, e = n * (t + 1) / T;
  ThreadAcc& acc = acc_[t];
  acc.local = acc.gravity = acc.boundary = acc.max_disp2 = 0.0;
  acc.bad = false;
  if (settings.track_energy) {
    first_kick_ ? integrate_range<true, true>(b, e, acc) : integrate_range<true, false>(b, e, acc);
  } else {
    first_kick_ ? integrate_range<false, true>(b, e, acc)
                : integrate_range<false, false>(b, e, acc);
  }
}

// Serial part after the integration pass; returns false when the state went non-finite.
bool World::finish_integrate() {
  const double dt = dt_;
  increment_dt_ = dt;  // the positions moved by v dt: the coming force pass integrates that
  double local = 0.0, gravity = 0.0, boundary = 0.0, max_d2 = 0.0;
  bool bad = false;
  if (clumps.size() > 0) integrate_clumps(local, gravity, boundary, max_d2);
  for (const ThreadAcc& a : acc_) {
    local += a.local;
    gravity += a.gravity;
    boundary += a.boundary;
    max_d2 = std::max(max_d2, a.max_disp2);
    bad = bad || a.bad;
  }
  double wall_disp2 = 0.0;
  for (Wall& W : walls) {
    W.p1 = W.p1 + dt * W.v1;
    W.p2 = W.p2 + dt * W.v2;
    const Vec2 d1 = W.p1 - W.p1_build, d2 = W.p2 - W.p2_build;
    wall_disp2 = std::max({wall_disp2, dot(d1, d1), dot(d2, d2)});
  }
  if (settings.track_energy) {
    ledger_.local_damping += local;
    ledger_.gravity_work += gravity;
    ledger_.boundary_work += boundary + dt * wall_power_;
  }
  max_disp_ = std::sqrt(max_d2);
  max_wall_disp_ = std::max(max_wall_disp_, std::sqrt(wall_disp2));
  first_kick_ = false;
  ++step_;
  time_ = time_base_ + static_cast<double>(step_ - step_base_) * dt_;
  return !bad;
}

// One parallel region per step: integrate, (serially) book-keep and rebuild if needed, then the
// force pass. Exceptions may not cross the region, so a blow-up is flagged and raised after it.
void World::step() {
  if (!loads.empty() || !drives.empty()) apply_loads(*this);
  if (!servos.empty()) update_servos(*this, servos);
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

// ---------------------------------------------------------------------------------------------
// Rigid clumps

void World::setup_clumps() {
  const std::size_t nc = clumps.size();
  for (std::size_t c = 0; c < nc; ++c) {
    std::vector<Circle> circles;
    double density = 0.0;
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::int32_t tag = clumps.member_tag[static_cast<std::size_t>(k)];
      if (tag < 0 || static_cast<std::size_t>(tag) >= discs.size()) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": unknown disc");
      }
      const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(tag)]);
      if (discs.fixed[i] == 1) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": disc " +
                                    std::to_string(discs.id[i]) + " is fixed");
      }
      if (discs.clump[i] >= 0 && discs.clump[i] != static_cast<std::int32_t>(c)) {
        throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": disc " +
                                    std::to_string(discs.id[i]) + " is already in another clump");
      }
      discs.clump[i] = static_cast<std::int32_t>(c);
      circles.push_back({discs.x[i], discs.y[i], discs.radius[i]});
      // The members' own density (mass / area), so a per-disc mass given by the scene holds.
      if (density == 0.0) density = discs.mass[i] / (M_PI * discs.radius[i] * discs.radius[i]);
    }
    if (circles.empty()) {
      throw std::invalid_argument("clump " + std::to_string(clumps.id[c]) + ": has no discs");
    }
    // Union of the member discs (overlaps counted once), density of the first member.
    const AreaProperties ap = union_properties(circles);
    clumps.mass[c] = density * ap.area;
    clumps.inertia[c] = density * ap.polar;
    clumps.x[c] = ap.cx;
    clumps.y[c] = ap.cy;
    clumps.theta[c] = 0.0;
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::size_t ku = static_cast<std::size_t>(k);
      const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(clumps.member_tag[ku])]);
      clumps.rx[ku] = discs.x[i] - ap.cx;
      clumps.ry[ku] = discs.y[i] - ap.cy;
      discs.fixed[i] = 2;
      discs.grain[i] = clumps.id[c];
      discs.inv_mass[i] = 1.0 / clumps.mass[c];  // dashpots see the body's mass
      discs.inv_inertia[i] = 1.0 / clumps.inertia[c];
    }
    place_members(c);
  }
}

// Member positions and velocities from the body: x = x_G + R(theta) r, v = v_G + omega z x (x - x_G).
void World::place_members(std::size_t c) {
  const double ct = std::cos(clumps.theta[c]), st = std::sin(clumps.theta[c]);
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t ku = static_cast<std::size_t>(k);
    const std::size_t i = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(clumps.member_tag[ku])]);
    const double ox = ct * clumps.rx[ku] - st * clumps.ry[ku];
    const double oy = st * clumps.rx[ku] + ct * clumps.ry[ku];
    discs.x[i] = clumps.x[c] + ox;
    discs.y[i] = clumps.y[c] + oy;
    discs.vx[i] = clumps.vx[c] - clumps.omega[c] * oy;
    discs.vy[i] = clumps.vy[c] + clumps.omega[c] * ox;
    discs.omega[i] = clumps.omega[c];
    discs.theta[i] = clumps.theta[c];
  }
}

// Resultant force (with gravity and external loads) and moment about the centroid.
void World::clump_resultant(std::size_t c, double& Fx, double& Fy, double& M) const {
  Fx = clumps.mass[c] * settings.gravity.x + clumps.ext_fx[c];
  Fy = clumps.mass[c] * settings.gravity.y + clumps.ext_fy[c];
  M = clumps.ext_m[c];
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t i = static_cast<std::size_t>(
        index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
    const double fx = discs.fx[i] + discs.ext_fx[i], fy = discs.fy[i] + discs.ext_fy[i];
    Fx += fx;
    Fy += fy;
    M += discs.moment[i] + discs.ext_m[i] + (discs.x[i] - clumps.x[c]) * fy -
         (discs.y[i] - clumps.y[c]) * fx;
  }
}

// External loads on clump c (on the body and on its members) as a resultant about the centroid.
void World::clump_external(std::size_t c, double& Fx, double& Fy, double& M) const {
  Fx = clumps.ext_fx[c];
  Fy = clumps.ext_fy[c];
  M = clumps.ext_m[c];
  for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
    const std::size_t i = static_cast<std::size_t>(
        index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
    Fx += discs.ext_fx[i];
    Fy += discs.ext_fy[i];
    M += discs.ext_m[i] + (discs.x[i] - clumps.x[c]) * discs.ext_fy[i] - (discs.y[i] - clumps.y[c]) * discs.ext_fx[i];
  }
}

// Leapfrog of the clumps' three degrees of freedom. The members have not moved yet
// (integrate_range leaves them), so the moment is taken with the lever arms of the positions the
// forces were computed at; then the members are placed from the moved body.
void World::integrate_clumps(double& local, double& gravity, double& boundary, double& max_d2) {
  const double dt = dt_, h = first_kick_ ? 0.5 * dt : dt;
  const double alpha = settings.local_damping;
  const bool energy = settings.track_energy;
  for (std::size_t c = 0; c < clumps.size(); ++c) {
    double Fx, Fy, M;
    clump_resultant(c, Fx, Fy, M);
    clumps.fx[c] = Fx;
    clumps.fy[c] = Fy;
    clumps.moment[c] = M;
    const double Fdx = -alpha * std::fabs(Fx) * sign_of(clumps.vx[c]);
    const double Fdy = -alpha * std::fabs(Fy) * sign_of(clumps.vy[c]);
    const double Fdm = -alpha * std::fabs(M) * sign_of(clumps.omega[c]);
    const double ax = (Fx + Fdx) / clumps.mass[c], ay = (Fy + Fdy) / clumps.mass[c];
    const double aw = (M + Fdm) / clumps.inertia[c];
    if (energy) {
      const double sx = first_kick_ ? clumps.vx[c] : clumps.vx[c] + 0.5 * dt * ax;
      const double sy = first_kick_ ? clumps.vy[c] : clumps.vy[c] + 0.5 * dt * ay;
      const double sw = first_kick_ ? clumps.omega[c] : clumps.omega[c] + 0.5 * dt * aw;
      local -= dt * (Fdx * sx + Fdy * sy + Fdm * sw);
    }
    clumps.vx[c] += h * ax;
    clumps.vy[c] += h * ay;
    clumps.omega[c] += h * aw;
    if (energy) {  // over the step's displacement, as on free discs
      gravity += dt * clumps.mass[c] *
                 (settings.gravity.x * clumps.vx[c] + settings.gravity.y * clumps.vy[c]);
      double Ex, Ey, Em;
      clump_external(c, Ex, Ey, Em);
      boundary += dt * (Ex * clumps.vx[c] + Ey * clumps.vy[c] + Em * clumps.omega[c]);
    }
    clumps.x[c] += dt * clumps.vx[c];
    clumps.y[c] += dt * clumps.vy[c];
    clumps.theta[c] += dt * clumps.omega[c];
    place_members(c);
    for (std::int32_t k = clumps.member_start[c]; k < clumps.member_start[c + 1]; ++k) {
      const std::size_t i = static_cast<std::size_t>(
          index_of_tag_[static_cast<std::size_t>(clumps.member_tag[static_cast<std::size_t>(k)])]);
      const double ddx = discs.x[i] - discs.x_build[i], ddy = discs.y[i] - discs.y_build[i];
      max_d2 = std::max(max_d2, ddx * ddx + ddy * ddy);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Diagnostics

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
  const std::size_t n = discs.size();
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
  for (std::size_t c = 0; c < clumps.size(); ++c) {
    double vx, vy, w;
    clump_sync_velocity(c, vx, vy, w);
    e.kinetic += 0.5 * clumps.mass[c] * (vx * vx + vy * vy) + 0.5 * clumps.inertia[c] * w * w;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      const double dx = discs.x[j] + shift_x_[pairs_.image[pu]] - discs.x[i];
      const double dy = discs.y[j] + shift_y_[pairs_.image[pu]] - discs.y[i];
      const double overlap = discs.radius[i] + discs.radius[j] - std::sqrt(dx * dx + dy * dy);
      if (overlap < 0.0) continue;
      const ContactParams& cp = pair_params(i, j);
      e.strain += 0.5 * cp.kn * overlap * overlap;
      if (cp.ks > 0.0) e.strain += pair_fs_[pu] * pair_fs_[pu] / (2.0 * cp.ks);
      if (cp.rolling_friction > 0.0) {
        const double reff = series(discs.radius[i], discs.radius[j]);
        e.strain += RollingLaw::stored(RollingLaw::stiffness(cp.rolling_stiffness, cp.kn, cp.rolling_friction, reff),
                                       pair_mr_[pu]);
      }
    }
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q) {
      const std::size_t qu = static_cast<std::size_t>(q);
      if (!wactive_[qu]) continue;
      const ContactParams& cp = wall_params(static_cast<std::size_t>(wall_pairs_.wall[qu]), i);
      e.strain += 0.5 * cp.kn * wov_[qu] * wov_[qu];
      if (cp.ks > 0.0) e.strain += wall_fs_[qu] * wall_fs_[qu] / (2.0 * cp.ks);
      e.strain += RollingLaw::stored(
          RollingLaw::stiffness(cp.rolling_stiffness, cp.kn, cp.rolling_friction, discs.radius[i]), wall_mr_[qu]);
    }
  }
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (bonds.state[b]) continue;
    const double A = bonds.area[b], I = bonds.inertia[b];
    e.bond_strain += bonds.fn[b] * bonds.fn[b] / (2.0 * bonds.kn[b] * A) +
                     (bonds.ks[b] > 0.0 ? bonds.fs[b] * bonds.fs[b] / (2.0 * bonds.ks[b] * A) : 0.0) +
                     bonds.moment[b] * bonds.moment[b] / (2.0 * bonds.kn[b] * I);
  }
  return e;
}

std::vector<ContactView> World::contacts() const {
  std::vector<ContactView> out;
  const std::size_t n = discs.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      const double dx = discs.x[j] + shift_x_[pairs_.image[pu]] - discs.x[i];
      const double dy = discs.y[j] + shift_y_[pairs_.image[pu]] - discs.y[i];
      const double d = std::sqrt(dx * dx + dy * dy);
      const double overlap = discs.radius[i] + discs.radius[j] - d;
      if (overlap < 0.0) continue;
      ContactView c;
      c.i = discs.id[i];
      c.j = discs.id[j];
      c.fn = pair_params(i, j).kn * overlap;
      c.fs = pair_fs_[pu];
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
      c.fn = wall_params(wi, i).kn * wov_[qu];
      c.fs = wall_fs_[qu];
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
    if (cell.any()) {
      int kx, ky;
      cell.minimum_image(dx, dy, kx, ky);
      dx += kx * cell.lx();
      dy += ky * cell.ly();
    }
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
      const double dx = discs.x[j] + shift_x_[pairs_.image[pu]] - discs.x[i];
      const double dy = discs.y[j] + shift_y_[pairs_.image[pu]] - discs.y[i];
      const double ov = discs.radius[i] + discs.radius[j] - std::sqrt(dx * dx + dy * dy);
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
