#include "dem/neighbor.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ts::dem {
namespace {

// Distinct cell indices of the 3-cell stencil around c in a dimension of n cells.
int stencil(int c, int n, bool periodic, int out[3]) {
  int k = 0;
  for (int d = -1; d <= 1; ++d) {
    int q = c + d;
    if (periodic) {
      q = ((q % n) + n) % n;
    } else if (q < 0 || q >= n) {
      continue;
    }
    bool seen = false;
    for (int m = 0; m < k; ++m) seen = seen || out[m] == q;
    if (!seen) out[k++] = q;
  }
  return k;
}

double segment_distance2(double px, double py, const Wall& w) {
  const double ex = w.p2.x - w.p1.x, ey = w.p2.y - w.p1.y;
  const double l2 = ex * ex + ey * ey;
  double t = l2 > 0.0 ? ((px - w.p1.x) * ex + (py - w.p1.y) * ey) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double qx = w.p1.x + t * ex - px, qy = w.p1.y + t * ey - py;
  return qx * qx + qy * qy;
}

}  // namespace

void NeighborSearch::bin(const Discs& d, const PeriodicCell& cell, double skin) {
  const std::size_t n = d.size();
  double rmin = 1e300, rmax = 0.0;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    rmin = std::min(rmin, d.radius[i]);
    rmax = std::max(rmax, d.radius[i]);
    xmin = std::min(xmin, d.x[i]);
    xmax = std::max(xmax, d.x[i]);
    ymin = std::min(ymin, d.y[i]);
    ymax = std::max(ymax, d.y[i]);
  }
  // Size classes by factors of two in radius, at most 8.
  int n_levels = 1;
  if (n > 0 && rmax > 2.0 * rmin) {
    n_levels = std::min(8, static_cast<int>(std::floor(std::log2(rmax / rmin))) + 1);
  }
  levels_.assign(static_cast<std::size_t>(n_levels), Level{});
  level_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    int l = n_levels == 1 ? 0
                          : std::min(n_levels - 1,
                                     static_cast<int>(std::floor(std::log2(d.radius[i] / rmin))));
    level_of_[i] = l;
    levels_[static_cast<std::size_t>(l)].rmax =
        std::max(levels_[static_cast<std::size_t>(l)].rmax, d.radius[i]);
  }
  // Count members per level to cap grid sizes.
  std::vector<std::size_t> members(static_cast<std::size_t>(n_levels), 0);
  for (std::size_t i = 0; i < n; ++i) ++members[static_cast<std::size_t>(level_of_[i])];

  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& L = levels_[l];
    if (members[l] == 0) continue;
    const double h = 2.0 * L.rmax + skin;
    auto setup = [&](bool periodic, double lo, double hi, double dmin, double dmax, double& o,
                     double& c, int& nc) {
      if (periodic) {
        const double len = hi - lo;
        nc = std::max(1, static_cast<int>(std::floor(len / h)));
        o = lo;
        c = len / nc;
      } else {
        o = dmin - 0.5 * h;
        const double ext = (dmax - dmin) + h;
        nc = std::max(1, static_cast<int>(std::floor(ext / h)) + 1);
        c = h;
      }
    };
    setup(cell.px, cell.xlo, cell.xhi, xmin, xmax, L.ox, L.cx, L.nx);
    setup(cell.py, cell.ylo, cell.yhi, ymin, ymax, L.oy, L.cy, L.ny);
    // Cap the cell count (a few stray discs far away must not blow up memory): enlarge
    // cells in the non-periodic dimensions, which keeps the stencil valid.
    const double cap = 4.0 * static_cast<double>(members[l]) + 64.0;
    while (static_cast<double>(L.nx) * static_cast<double>(L.ny) > cap) {
      if (!cell.px && L.nx > 1) {
        L.cx *= 2.0;
        L.nx = (L.nx + 1) / 2;
      } else if (!cell.py && L.ny > 1) {
        L.cy *= 2.0;
        L.ny = (L.ny + 1) / 2;
      } else {
        break;
      }
    }
    L.cell_start.assign(static_cast<std::size_t>(L.nx) * static_cast<std::size_t>(L.ny) + 1, 0);
  }
  // Counting sort of discs into their level's cells.
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Level& L = levels_[static_cast<std::size_t>(level_of_[i])];
    int cx = std::clamp(static_cast<int>(std::floor((d.x[i] - L.ox) / L.cx)), 0, L.nx - 1);
    int cy = std::clamp(static_cast<int>(std::floor((d.y[i] - L.oy) / L.cy)), 0, L.ny - 1);
    cell_of_[i] = cx + L.nx * cy;
    ++L.cell_start[static_cast<std::size_t>(cell_of_[i]) + 1];
  }
  for (Level& L : levels_) {
    std::partial_sum(L.cell_start.begin(), L.cell_start.end(), L.cell_start.begin());
    L.items.assign(L.cell_start.empty() ? 0 : static_cast<std::size_t>(L.cell_start.back()), 0);
  }
  std::vector<std::vector<std::int32_t>> fill(levels_.size());
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    fill[l].assign(levels_[l].cell_start.begin(),
                   levels_[l].cell_start.empty() ? levels_[l].cell_start.begin()
                                                 : levels_[l].cell_start.end() - 1);
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t l = static_cast<std::size_t>(level_of_[i]);
    levels_[l].items[static_cast<std::size_t>(fill[l][static_cast<std::size_t>(cell_of_[i])]++)] =
        static_cast<std::int32_t>(i);
  }
}

void NeighborSearch::build(const Discs& d, const std::vector<Wall>& walls,
                           const PeriodicCell& cell, double skin, PairTopology& pairs,
                           WallTopology& wall_pairs) {
  const std::size_t n = d.size();
  bin(d, cell, skin);
  found_.clear();
  found_image_.clear();

  for (std::size_t i = 0; i < n; ++i) {
    const int a = level_of_[i];
    const double xi = d.x[i], yi = d.y[i], ri = d.radius[i];
    for (std::size_t b = static_cast<std::size_t>(a); b < levels_.size(); ++b) {
      const Level& L = levels_[b];
      if (L.items.empty()) continue;
      int cx = std::clamp(static_cast<int>(std::floor((xi - L.ox) / L.cx)), 0, L.nx - 1);
      int cy = std::clamp(static_cast<int>(std::floor((yi - L.oy) / L.cy)), 0, L.ny - 1);
      int sx[3], sy[3];
      const int kx_n = stencil(cx, L.nx, cell.px, sx);
      const int ky_n = stencil(cy, L.ny, cell.py, sy);
      for (int qy = 0; qy < ky_n; ++qy) {
        for (int qx = 0; qx < kx_n; ++qx) {
          const std::size_t c = static_cast<std::size_t>(sx[qx] + L.nx * sy[qy]);
          for (std::int32_t q = L.cell_start[c]; q < L.cell_start[c + 1]; ++q) {
            const std::size_t j = static_cast<std::size_t>(L.items[static_cast<std::size_t>(q)]);
            if (static_cast<int>(b) == a && j <= i) continue;
            if (d.fixed[i] == 1 && d.fixed[j] == 1) continue;
            if (d.clump[i] >= 0 && d.clump[i] == d.clump[j]) continue;  // one rigid body
            double dx = d.x[j] - xi, dy = d.y[j] - yi;
            int kx = 0, ky = 0;
            cell.minimum_image(dx, dy, kx, ky);
            dx += kx * cell.lx();
            dy += ky * cell.ly();
            const double cut = ri + d.radius[j] + skin;
            if (dx * dx + dy * dy >= cut * cut) continue;
            const std::uint64_t lo = std::min(i, j), hi = std::max(i, j);
            found_.push_back(lo << 32 | hi);
            found_image_.push_back(i < j ? image_code(kx, ky) : image_code(-kx, -ky));
          }
        }
      }
    }
  }
  // CSR by the lower index, rows sorted by the higher one (deterministic order).
  order_.resize(found_.size());
  std::iota(order_.begin(), order_.end(), 0);
  std::sort(order_.begin(), order_.end(), [&](std::int32_t p, std::int32_t q) {
    return found_[static_cast<std::size_t>(p)] < found_[static_cast<std::size_t>(q)];
  });
  pairs.row_start.assign(n + 1, 0);
  pairs.j.resize(found_.size());
  pairs.image.resize(found_.size());
  for (std::size_t k = 0; k < order_.size(); ++k) {
    const std::size_t p = static_cast<std::size_t>(order_[k]);
    const std::uint64_t key = found_[p];
    ++pairs.row_start[(key >> 32) + 1];
    pairs.j[k] = static_cast<std::int32_t>(key & 0xffffffffu);
    pairs.image[k] = found_image_[p];
  }
  std::partial_sum(pairs.row_start.begin(), pairs.row_start.end(), pairs.row_start.begin());

  // Disc-wall candidates: walls are few, so test each against each disc's reach.
  wall_pairs.row_start.assign(n + 1, 0);
  wall_pairs.wall.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (d.fixed[i] != 1) {
      for (std::size_t w = 0; w < walls.size(); ++w) {
        const double cut = d.radius[i] + skin;
        if (segment_distance2(d.x[i], d.y[i], walls[w]) < cut * cut) {
          wall_pairs.wall.push_back(static_cast<std::int32_t>(w));
        }
      }
    }
    wall_pairs.row_start[i + 1] = static_cast<std::int32_t>(wall_pairs.wall.size());
  }
}

}  // namespace ts::dem
