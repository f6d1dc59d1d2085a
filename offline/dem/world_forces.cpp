// World: the force pass. Pair, wall and bond kernels each compute a contact's force once into
// per-contact slots; the gather sums them per disc in a fixed order (deterministic for any
// thread count); the serial finish books energies, wall resultants and bond-break events.

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <utility>

#include "dem/contact_law.hpp"
#include "dem/world.hpp"
#include "dem/world_detail.hpp"

namespace ts::dem {
namespace {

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


// One pass over the listed pairs, branch-free so it vectorizes: each pair's force is computed
// once by the contact law (contact_law.hpp) and written to per-pair outputs, with the overlap
// it found; compute_forces() gathers them per disc.
template <bool Periodic, bool Energy, bool SingleMaterial, unsigned Opt>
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
  std::array<double*, ContactLaw::kHistory> hist;
  for (std::size_t q = 0; q < hist.size(); ++q) hist[q] = pair_hist_[q].data();
  double* __restrict ov = pair_ov_.data();
  double* __restrict ofx = out_fx_.data();
  double* __restrict ofy = out_fy_.data();
  double* __restrict omi = out_mi_.data();
  double* __restrict omj = out_mj_.data();
  const double* __restrict columns = pair_columns_.data();
  const std::size_t n_mat = materials.size(), n_types = pair_table_.size();
  const ContactParams single = pair_table_[0];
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
    double root_mstar = 0.0, spin = 0.0, reff = 0.0;
    if constexpr ((Opt & ContactLaw::kDamped) != 0) {
      const double inv_sum = (fixed[i] == 1 ? 0.0 : inv_m[i]) + (fixed[j] == 1 ? 0.0 : inv_m[j]);
      root_mstar = inv_sum > 0.0 ? std::sqrt(1.0 / inv_sum) : 0.0;
    }
    if constexpr ((Opt & ContactLaw::kRolls) != 0) {
      spin = w[j] - w[i];
      reff = ri * rj / rsum;
    }
    const std::size_t k = SingleMaterial ? 0
                                         : static_cast<std::size_t>(mat[i]) * n_mat +
                                               static_cast<std::size_t>(mat[j]);
    double push, shear, moment, slip_work, viscous_work, rolling_work;
    ContactLaw::evaluate_at<Opt, SingleMaterial>(single, columns, n_types, k, hist.data(), p, active, overlap, vn, vs,
                                                 spin, reff, root_mstar, dt, push, shear, moment, slip_work,
                                                 viscous_work, rolling_work);
    ov[p] = rsum - d;
    ofx[p] = push * nx - shear * ny;
    ofy[p] = push * ny + shear * nx;
    omi[p] = -ai * shear - moment;
    omj[p] = -aj * shear + moment;
    contacts += active ? 1 : 0;
    excess += overlap > limit * std::min(ri, rj) ? 1 : 0;
    if constexpr (Energy) {
      friction += slip_work;
      viscous += viscous_work;
      rolling += rolling_work;
    }
  }
  acc.friction += friction;
  acc.viscous += viscous;
  acc.rolling += rolling;
  if (excess > 0) acc.max_overlap = std::max(acc.max_overlap, 2.0 * limit);
  acc.contacts += contacts;
}

// The closest segment of each surface that disc i touches (Wall::surface), marked in wwin_; when
// it is not the segment that held the surface's contact history, the history moves to it. The
// holder: the segment in touch at the last pass (wactive_ is still the last pass's: this runs
// before the row's entries are evaluated), else, after a rebuild reset wactive_, the one whose
// shear spring a rebuild carried (slot 0, used by every contact law; other slots may hold values
// of a sub-model a reconfigure switched off). Serial per disc: its row is in one thread.
void World::surface_winners(std::size_t i) {
  const std::int32_t r0 = wall_pairs_.row_start[i], r1 = wall_pairs_.row_start[i + 1];
  const double xi = discs.x[i], yi = discs.y[i], r2 = discs.radius[i] * discs.radius[i];
  for (std::int32_t e = r0; e < r1; ++e) wwin_[static_cast<std::size_t>(e)] = 0;
  for (std::int32_t e = r0; e < r1; ++e) {
    const std::size_t eu = static_cast<std::size_t>(e);
    const Wall& W = walls[static_cast<std::size_t>(wall_pairs_.wall[eu])];
    if (W.surface == 0) continue;
    // The surface's first entry in this row decides for all of its entries.
    bool first = true;
    for (std::int32_t f = r0; f < e && first; ++f)
      first = walls[static_cast<std::size_t>(wall_pairs_.wall[static_cast<std::size_t>(f)])].surface != W.surface;
    if (!first) continue;
    std::int32_t best = -1, holder = -1, carried = -1;
    double best_d2 = r2;
    for (std::int32_t f = e; f < r1; ++f) {
      const std::size_t fu = static_cast<std::size_t>(f);
      const Wall& U = walls[static_cast<std::size_t>(wall_pairs_.wall[fu])];
      if (U.surface != W.surface) continue;
      double t, qx, qy;
      project(U, xi, yi, t, qx, qy);
      const double d2 = (xi - qx) * (xi - qx) + (yi - qy) * (yi - qy);
      if (d2 < best_d2) {  // strictly closer: the first (lowest entry) wins a tie
        best_d2 = d2;
        best = f;
      }
      if (holder < 0 && wactive_[fu]) holder = f;
      if (ContactLaw::kHistory > 0 && carried < 0 && wall_hist_[0][fu] != 0.0) carried = f;
    }
    if (holder < 0) holder = carried;
    if (best < 0) continue;
    wwin_[static_cast<std::size_t>(best)] = 1;
    if (holder >= 0 && holder != best) {
      for (int q = 0; q < ContactLaw::kHistory; ++q) {
        auto& h = wall_hist_[static_cast<std::size_t>(q)];
        h[static_cast<std::size_t>(best)] = h[static_cast<std::size_t>(holder)];
        h[static_cast<std::size_t>(holder)] = 0.0;
      }
    }
  }
}

// Disc-wall entries (the wall is the first body, the disc the second), through the same law.
template <bool Energy, unsigned Opt, bool Surfaces>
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
    // At a disc's first entry (ranges are whole rows: force_part): its one contact with each
    // surface (Wall::surface), the closest segment in touch, and the contact's history moved to it
    // from the segment that held it.
    if constexpr (Surfaces)
      if (static_cast<std::int32_t>(e) == wall_pairs_.row_start[i]) surface_winners(i);
    double t, qx, qy;
    project(W, xi, yi, t, qx, qy);
    const double dx = xi - qx, dy = yi - qy;
    const double d2 = dx * dx + dy * dy;
    bool active = d2 < ri * ri;
    if constexpr (Surfaces) active = active && (W.surface == 0 || wwin_[e]);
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
        if constexpr (Surfaces)
          if (W.surface > 0 && U.surface == W.surface) continue;  // one surface: its closest segment decides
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
    ContactKinematics c;
    c.active = active;
    c.overlap = active ? ri - d : 0.0;
    const double a = ri - 0.5 * c.overlap;
    const double vwx = (1.0 - t) * W.v1.x + t * W.v2.x;
    const double vwy = (1.0 - t) * W.v1.y + t * W.v2.y;
    const double rvx = vxi - vwx, rvy = vyi - vwy;
    c.vn = rvx * nx + rvy * ny;
    c.vs = -rvx * ny + rvy * nx - a * wi;
    c.spin = wi;  // the wall does not spin
    c.reff = ri;
    const double inv_mi = discs.fixed[i] == 1 ? 0.0 : discs.inv_mass[i];
    c.root_mstar = inv_mi > 0.0 ? std::sqrt(1.0 / inv_mi) : 0.0;
    c.dt = dt;
    const ContactLaw::Outcome out = ContactLaw::evaluate<Opt>(wall_params(wi_idx, i), c, history_at(wall_hist_, e));
    const ContactResponse& res = out.r;
    for (std::size_t q = 0; q < out.h.size(); ++q) wall_hist_[q][e] = out.h[q];
    const double Fx = res.push * nx - res.shear * ny;  // force on the disc
    const double Fy = res.push * ny + res.shear * nx;
    wfx_[e] = -Fx;
    wfy_[e] = -Fy;
    wmd_[e] = -a * res.shear + res.moment;
    wcx_[e] = xi - a * nx;
    wcy_[e] = yi - a * ny;
    wxi_[e] = t;
    wov_[e] = c.overlap;
    wactive_[e] = active ? 1 : 0;
    wpow_[e] = Fx * vwx + Fy * vwy;  // power the wall delivers to the disc
    if (active) {
      ++wall_contacts;
      max_overlap = std::max(max_overlap, c.overlap / ri);
    }
    if constexpr (Energy) {
      friction += res.friction;
      viscous += res.viscous;
      rolling += res.rolling;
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
  bond_state32_.resize(nb);
  bond_break32_.resize(nb);
  bond_tan_phi_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    bond_tan_phi_[b] = bonds.friction_deg[b] > 0.0 ? std::tan(bonds.friction_deg[b] * M_PI / 180.0)
                                                   : 0.0;
  }
}

// Parallel bonds (bonds.hpp): incremental forces, edge stresses, breakage.
// Written without branches (alive and breaking are masks) and without byte loads or stores
// (GCC 12 does not vectorize a loop mixing them with doubles) so the loop vectorizes; the few
// bonds that break are marked and collected in a second, scalar pass.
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
  std::int32_t* __restrict state32 = bond_state32_.data();
  std::int32_t* __restrict mode32 = bond_break32_.data();
  double* __restrict ofx = bfx_.data();
  double* __restrict ofy = bfy_.data();
  double* __restrict oma = bma_.data();
  double* __restrict omb = bmb_.data();
  const bool px = cell.px, py = cell.py;
  const double lx = px ? cell.lx() : 0.0, ly = py ? cell.ly() : 0.0;
  const double inv_lx = px ? 1.0 / lx : 0.0, inv_ly = py ? 1.0 / ly : 0.0;
  double released = 0.0;
  std::int64_t breaks = 0;
  for (std::size_t b = begin; b < end; ++b) state32[b] = state[b];
#pragma omp simd reduction(+ : released, breaks)
  for (std::size_t b = begin; b < end; ++b) {
    const bool alive = state32[b] == 0;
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
    const bool breaking = alive & (tension | shear);  // & and |, not && and ||: no branches, so it vectorizes
    const bool carries = alive & !breaking;
    mode32[b] = breaking ? (tension ? 1 : 2) : 0;
    breaks += breaking ? 1 : 0;
    if constexpr (Energy) {
      const double stored = bond_stored_energy(fn, fs, m, knA, ksA, knI);
      released += breaking ? stored : 0.0;
    }
    // Force on B: -Fn n + Fs s (tension pulls B back towards A).
    ofx[b] = carries ? -fn * nx - fs * ny : 0.0;
    ofy[b] = carries ? -fn * ny + fs * nx : 0.0;
    omb[b] = carries ? -ab * fs + m : 0.0;
    oma[b] = carries ? -aa * fs - m : 0.0;
  }
  for (std::size_t b = begin; b < end; ++b) flag[b] = mode32[b] != 0 ? 1 : 0;
  if (breaks > 0) {
    for (std::size_t b = begin; b < end; ++b) {
      if (!flag[b]) continue;
      state[b] = static_cast<std::uint8_t>(mode32[b]);
      acc.broken.push_back(static_cast<std::int32_t>(b));
    }
  }
  acc.bond_break += released;
}

// The parallel part of the force pass, run by thread t of T inside a parallel region: pair and
// wall kernels on a 1/T share each, a barrier, then the gather for a 1/T share of the discs.
void World::force_part(std::size_t t, std::size_t T, ProfileClock* clock) {
  using Kernel = void (World::*)(std::size_t, std::size_t, ThreadAcc&);
  constexpr unsigned kOpt = ContactLaw::kOptionalCombinations;
  // Pair kernels by index ((periodic * 2 + energy) * 2 + single material) * kOpt + optional
  // sub-models in use; wall kernels by (surfaces * 2 + energy) * kOpt + optional.
  static constexpr auto pair_kernels = []<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<Kernel, sizeof...(I)>{
        &World::pair_forces<((I / kOpt) & 4) != 0, ((I / kOpt) & 2) != 0, ((I / kOpt) & 1) != 0,
                            static_cast<unsigned>(I % kOpt)>...};
  }(std::make_index_sequence<8 * kOpt>{});
  static constexpr auto wall_kernels = []<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<Kernel, sizeof...(I)>{
        &World::wall_forces<((I / kOpt) & 1) != 0, static_cast<unsigned>(I % kOpt), ((I / kOpt) & 2) != 0>...};
  }(std::make_index_sequence<4 * kOpt>{});
  const std::size_t energy = settings.track_energy ? 1 : 0;
  const std::size_t flags = (cell.any() ? 4 : 0) + 2 * energy + (materials.size() == 1 ? 1 : 0);
  const Kernel pair_kernel = pair_kernels[flags * kOpt + optional_];
  const Kernel wall_kernel = wall_kernels[((any_surface_ ? 2 : 0) + energy) * kOpt + optional_];
  const std::size_t n = discs.size();
  const std::size_t np = pairs_.size(), nw = wall_pairs_.size();
  const std::int32_t* __restrict wrow = wall_pairs_.row_start.data();
  ThreadAcc& acc = acc_[t];
  acc.friction = acc.viscous = acc.max_overlap = acc.rolling = 0.0;
  acc.contacts = acc.wall_contacts = 0;
  acc.bond_break = 0.0;
  (this->*pair_kernel)(np * t / T, np * (t + 1) / T, acc);
  if (clock) clock->lap(profile.pairs);
  if (nw > 0) {
    // Whole rows per thread (a disc's surface contact is decided over its row: surface_winners).
    const std::size_t nd = wall_pairs_.row_start.size() - 1;
    auto cut = [&](std::size_t k) {
      return static_cast<std::size_t>(*std::lower_bound(wrow, wrow + nd + 1, static_cast<std::int32_t>(nw * k / T)));
    };
    (this->*wall_kernel)(cut(t), cut(t + 1), acc);
  }
  if (clock) clock->lap(profile.walls);
  const std::size_t nb = bonds.size();
  if (nb > 0) {
    settings.track_energy ? bond_forces<true>(nb * t / T, nb * (t + 1) / T, acc)
                          : bond_forces<false>(nb * t / T, nb * (t + 1) / T, acc);
  }
  if (clock) clock->lap(profile.bonds);
#pragma omp barrier
  gather_forces(n * t / T, n * (t + 1) / T);
  if (clock) clock->lap(profile.reduce);
}

// The discs' totals, summed in the same order whatever the thread count: each disc's pairs as
// first disc (-F), as second (+F), its walls, its bonds. (Tried: one flat, branch-free list of
// every disc's terms summed in four interleaved chains. On the TPSA model, 15 cycles, this pass
// took 1.1 s against 1.4 s on one thread, but 1.3 s against 1.0 s on two.)
void World::gather_forces(std::size_t begin, std::size_t end) {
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
  for (std::size_t k = begin; k < end; ++k) {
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
  detail::in_team(threads_, [this](std::size_t t, std::size_t T) { force_part(t, T); });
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
      W.power = 0.0;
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
      W.power += wpow_[e];
      wall_power_ += wpow_[e];
    }
    // The walls' work over the move just made, second half (finish_integrate: the first); none
    // at a pass without a move (compute_forces).
    if (settings.track_energy && increment_dt_ > 0.0) {
      for (Wall& W : walls) W.work += 0.5 * increment_dt_ * W.power;
      ledger_.boundary_work += 0.5 * increment_dt_ * wall_power_;
    }
  }
  // The prescribed degrees of freedom's reaction work over the move just made, second half (the
  // first in integrate_range); their velocity did not change in the kick.
  if (settings.track_energy && increment_dt_ > 0.0 && any_prescribed_) {
    double presc = 0.0;
    for (std::size_t i = 0; i < discs.size(); ++i) {
      if (discs.fixed[i] == 2) continue;
      const std::uint8_t pm = discs.fixed[i] == 1 ? std::uint8_t{7} : discs.prescribed[i];
      if (pm == 0) continue;
      presc += ((pm & 1) ? discs.fx[i] * discs.vx[i] : 0.0) + ((pm & 2) ? discs.fy[i] * discs.vy[i] : 0.0) +
               ((pm & 4) ? discs.moment[i] * discs.omega[i] : 0.0);
    }
    ledger_.boundary_work -= 0.5 * increment_dt_ * presc;
  }
  if (max_overlap > settings.max_overlap_ratio) report_blow_up();
}


}  // namespace ts::dem
