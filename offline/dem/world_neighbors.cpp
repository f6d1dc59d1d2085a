// World: neighbour-list maintenance. Rebuilds carry the contact history (shear springs,
// dashpot forces, rolling moments) keyed by the discs' permanent tags and the walls' ids.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "dem/world.hpp"

namespace ts::dem {
namespace {

// 16-bit interleave for Morton order.
inline std::uint32_t spread(std::uint32_t v) {
  v &= 0xffff;
  v = (v | (v << 8)) & 0x00ff00ff;
  v = (v | (v << 4)) & 0x0f0f0f0f;
  v = (v | (v << 2)) & 0x33333333;
  v = (v | (v << 1)) & 0x55555555;
  return v;
}

// Contact state carried across neighbour-list rebuilds (the contact law's history slots),
// keyed by the bodies' permanent tags.
using Carried = ContactLaw::History;
using Slots = std::array<std::vector<double>, ContactLaw::kHistory>;

bool carries_state(const Carried& c) {
  return std::any_of(c.begin(), c.end(), [](double v) { return v != 0.0; });
}

void assign(Slots& slots, std::size_t e, const Carried& c) {
  for (std::size_t q = 0; q < c.size(); ++q) slots[q][e] = c[q];
}

// Disc-wall history is keyed by the wall's id, not its index: walls added or removed between
// stages (a box base replaced by FE interface walls) must not inherit another wall's history.

}  // namespace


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
  if (initialized_ && settings.domain.bounded()) retire_lost();
  const std::size_t n = discs.size();
  // Keep contact history keyed by the discs' permanent tags (and the walls' ids).
  carry_pairs_.clear();
  carry_walls_.clear();
  for (std::size_t i = 0; i + 1 < pairs_.row_start.size(); ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const Carried c = history_at(pair_hist_, pu);
      if (!carries_state(c)) continue;
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      carry_pairs_.push_back({std::min(discs.tag[i], discs.tag[j]), std::max(discs.tag[i], discs.tag[j]), c});
    }
    for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
      const std::size_t eu = static_cast<std::size_t>(e);
      const Carried c = history_at(wall_hist_, eu);
      if (!carries_state(c)) continue;
      carry_walls_.push_back({discs.tag[i], built_wall_ids_[static_cast<std::size_t>(wall_pairs_.wall[eu])], c});
    }
  }
  // Bucket by tag (counting sort): a new contact finds its history among the few of its tag.
  const std::size_t tags = index_of_tag_.size();
  auto bucket = [tags](const auto& in, auto& out, std::vector<std::int32_t>& start, auto tag_of) {
    start.assign(tags + 1, 0);
    for (const auto& e : in) ++start[static_cast<std::size_t>(tag_of(e)) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    out.resize(in.size());
    for (const auto& e : in) out[static_cast<std::size_t>(start[static_cast<std::size_t>(tag_of(e))]++)] = e;
    for (std::size_t t = tags; t > 0; --t) start[t] = start[t - 1];  // back to the starts
    start[0] = 0;
  };
  bucket(carry_pairs_, carry_pairs_sorted_, carry_pair_start_, [](const CarriedPair& e) { return e.lo; });
  bucket(carry_walls_, carry_walls_sorted_, carry_wall_start_, [](const CarriedWall& e) { return e.tag; });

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

  if (initialized_ && settings.adaptive_skin > 0.0) grow_skins();
  else std::fill(discs.skin_extra.begin(), discs.skin_extra.end(), 0.0);
  search_.build(discs, walls, cell, skin_, pairs_, wall_pairs_);

  const std::size_t np = pairs_.size();
  for (auto& v : pair_hist_) v.assign(np, 0.0);
  if (!carry_pairs_.empty()) {
    // Blocks of discs as OpenMP tasks (the step's other threads wait in the rebuild's `single`):
    // each pair's slot is written by one task only.
    const std::size_t blocks = std::max<std::size_t>(1, std::min<std::size_t>(64, n / 256));
#pragma omp taskloop grainsize(1) default(shared)
    for (std::size_t blk = 0; blk < blocks; ++blk)
    for (std::size_t i = blk * n / blocks; i < (blk + 1) * n / blocks; ++i) {
      for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
        const std::size_t pu = static_cast<std::size_t>(p);
        const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
        const std::int32_t lo = std::min(discs.tag[i], discs.tag[j]), hi = std::max(discs.tag[i], discs.tag[j]);
        const auto l = static_cast<std::size_t>(lo);
        for (std::int32_t k = carry_pair_start_[l]; k < carry_pair_start_[l + 1]; ++k)
          if (carry_pairs_sorted_[static_cast<std::size_t>(k)].hi == hi) {
            assign(pair_hist_, pu, carry_pairs_sorted_[static_cast<std::size_t>(k)].h);
            break;
          }
      }
    }
  }
  const std::size_t nw = wall_pairs_.size();
  for (auto& v : wall_hist_) v.assign(nw, 0.0);
  if (!carry_walls_.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto t = static_cast<std::size_t>(discs.tag[i]);
      for (std::int32_t e = wall_pairs_.row_start[i]; e < wall_pairs_.row_start[i + 1]; ++e) {
        const std::size_t eu = static_cast<std::size_t>(e);
        const std::int64_t id = walls[static_cast<std::size_t>(wall_pairs_.wall[eu])].id;
        for (std::int32_t k = carry_wall_start_[t]; k < carry_wall_start_[t + 1]; ++k)
          if (carry_walls_sorted_[static_cast<std::size_t>(k)].wall == id) {
            assign(wall_hist_, eu, carry_walls_sorted_[static_cast<std::size_t>(k)].h);
            break;
          }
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
  pair_ov_.assign(np, -1.0);  // apart until the force pass measures it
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
  wwin_.assign(nw, 0);

  for (std::size_t i = 0; i < n; ++i) {
    discs.x_build[i] = discs.x[i];
    discs.y_build[i] = discs.y[i];
  }
  for (Wall& w : walls) {
    w.p1_build = w.p1;
    w.p2_build = w.p2;
  }
  built_wall_ids_.resize(walls.size());
  for (std::size_t k = 0; k < walls.size(); ++k) built_wall_ids_[k] = walls[k].id;
  max_disp_ = 0.0;
  max_wall_disp_ = 0.0;
  index_grown();
  // Automatic: one thread for a small world (a step of a few hundred discs costs less than
  // waking a second thread every step), the OpenMP default from kAutoThreadsMinDiscs on.
  set_threads(settings.threads > 0 ? settings.threads : (n < kAutoThreadsMinDiscs ? 1 : omp_get_max_threads()));
  // An automatic step, or mass scaling (inertial masses follow the contacts a disc gains, the step
  // stays mass_scaling_dt), is re-derived at every rebuild.
  if (initialized_ &&
      (settings.dt <= 0.0 || (settings.mass_scaling && settings.mass_scaling_dt > 0.0 && !settings.mass_scaling_fixed)))
    estimate_dt(false);
}

void World::grow_skins() {
  const std::size_t n = discs.size();
  const double half = 0.5 * skin_;
  // A periodic cell with walls gets no extras: walls are not imaged across a face and a
  // disc-wall pair is measured at the disc's unwrapped position, a limit the uniform skin has for
  // up to half a skin of travel past a face; an extra would widen it to many skins.
  if (cell.any() && !walls.empty()) {
    std::fill(discs.skin_extra.begin(), discs.skin_extra.end(), 0.0);
    return;
  }
  // The displacement since the last build at its minimum image: rebuild() has wrapped the
  // positions already, and a disc that crossed a face is not a disc that moved a cell length.
  auto moved = [this](std::size_t i) {
    double dx = discs.x[i] - discs.x_build[i], dy = discs.y[i] - discs.y_build[i];
    cell.shorten(dx, dy);
    return std::hypot(dx, dy);
  };
  scratch_disp_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (discs.fixed[i] == 0) scratch_disp_.push_back(moved(i));
  double bulk = 0.0;
  if (!scratch_disp_.empty()) {
    const auto k = scratch_disp_.begin() + static_cast<std::ptrdiff_t>(scratch_disp_.size() * 9 / 10);
    std::nth_element(scratch_disp_.begin(), k, scratch_disp_.end());
    bulk = *k;
  }
  // The bulk's pace, at least a tenth of the half skin (a bulk at rest does not give every disc
  // that moved at all the largest reach).
  bulk = std::max(bulk, 0.1 * half);
  const double cap = settings.adaptive_skin * skin_;
  // In a periodic cell the search's minimum image needs each length above 2 (2 r + skin) for the
  // searched radius r too (initialize checked it for the true radii).
  double limit = 1e300;
  if (cell.px) limit = std::min(limit, 0.25 * cell.lx() - 0.5 * skin_);
  if (cell.py) limit = std::min(limit, 0.25 * cell.ly() - 0.5 * skin_);
  for (std::size_t i = 0; i < n; ++i) {
    double extra = 0.0;
    if (discs.fixed[i] == 0) {
      // The reach it would need over the interval in which the bulk moves half the skin; only a
      // disc that would need at least twice the others' gets one (each costs a check per step).
      // `want` is the whole allowance; the extra is what it needs beyond the half skin.
      const double want = 1.5 * moved(i) * half / bulk;
      if (want >= 2.0 * half) extra = std::clamp(want - half, 0.0, std::max(0.0, std::min(cap, (1.0 - 1e-9) * limit - discs.radius[i])));
    }
    discs.skin_extra[i] = extra;
  }
}

void World::index_grown() {
  const std::size_t n = discs.size();
  plain_.assign(n, 1.0);
  grown_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (discs.skin_extra[i] > 0.0) {
      plain_[i] = 0.0;
      grown_.push_back(static_cast<std::int32_t>(i));
    }
}

void World::set_threads(int threads) {
  threads_ = std::max(1, threads);
  // Same size: keep the storage (this runs inside the step's parallel region at rebuilds).
  if (acc_.size() != static_cast<std::size_t>(threads_)) {
    acc_.assign(static_cast<std::size_t>(threads_), ThreadAcc{});
  }
}


}  // namespace ts::dem
