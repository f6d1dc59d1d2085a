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

// The radius a disc is searched with: its own plus its extra reach.
inline double reach_radius(const Discs& d, std::size_t i) { return d.radius[i] + d.skin_extra[i]; }

}  // namespace

void NeighborSearch::bin(const Discs& d, const PeriodicCell& cell, double skin) {
  const std::size_t n = d.size();
  double rmin = 1e300, rmax = 0.0;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    rmin = std::min(rmin, reach_radius(d, i));
    rmax = std::max(rmax, reach_radius(d, i));
    if (d.fixed[i] == kLostDisc) continue;  // retired where it left: no contacts, not in the grid's extent
    xmin = std::min(xmin, d.x[i]);
    xmax = std::max(xmax, d.x[i]);
    ymin = std::min(ymin, d.y[i]);
    ymax = std::max(ymax, d.y[i]);
  }
  if (xmin > xmax) xmin = xmax = ymin = ymax = 0.0;  // every disc lost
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
                                     static_cast<int>(std::floor(std::log2(reach_radius(d, i) / rmin))));
    level_of_[i] = l;
    levels_[static_cast<std::size_t>(l)].rmax =
        std::max(levels_[static_cast<std::size_t>(l)].rmax, reach_radius(d, i));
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
  // Counting sort of discs into their level's cells. A lost disc is in none (no pairs, and it
  // does not crowd an edge cell).
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (d.fixed[i] == kLostDisc) {
      cell_of_[i] = -1;
      continue;
    }
    Level& L = levels_[static_cast<std::size_t>(level_of_[i])];
    // Clamped before the cast (the value may be far outside int for a stray disc).
    const int cx = static_cast<int>(std::clamp(std::floor((d.x[i] - L.ox) / L.cx), 0.0, static_cast<double>(L.nx - 1)));
    const int cy = static_cast<int>(std::clamp(std::floor((d.y[i] - L.oy) / L.cy), 0.0, static_cast<double>(L.ny - 1)));
    cell_of_[i] = cx + L.nx * cy;
    ++L.cell_start[static_cast<std::size_t>(cell_of_[i]) + 1];
  }
  for (Level& L : levels_) {
    std::partial_sum(L.cell_start.begin(), L.cell_start.end(), L.cell_start.begin());
    const std::size_t m = L.cell_start.empty() ? 0 : static_cast<std::size_t>(L.cell_start.back());
    L.items.resize(m);
    L.x.resize(m);
    L.y.resize(m);
    L.r.resize(m);
    L.extra.resize(m);
    L.fixed1.resize(m);
    L.clump.resize(m);
    // A half stencil needs each neighbour cell distinct from the cell itself and from the
    // others: 3 or more cells across a periodic dimension.
    L.half = (!cell.px || L.nx >= 3) && (!cell.py || L.ny >= 3);
  }
  fill_.resize(levels_.size());
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    fill_[l].assign(levels_[l].cell_start.begin(),
                    levels_[l].cell_start.empty() ? levels_[l].cell_start.begin() : levels_[l].cell_start.end() - 1);
  }
  slot_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (cell_of_[i] < 0) {
      slot_of_[i] = -1;
      continue;
    }
    const std::size_t l = static_cast<std::size_t>(level_of_[i]);
    Level& L = levels_[l];
    const std::size_t q = static_cast<std::size_t>(fill_[l][static_cast<std::size_t>(cell_of_[i])]++);
    L.items[q] = static_cast<std::int32_t>(i);
    L.x[q] = d.x[i];
    L.y[q] = d.y[i];
    L.r[q] = reach_radius(d, i);
    L.extra[q] = d.skin_extra[i];
    L.fixed1[q] = d.fixed[i] == 1 ? 1 : 0;
    L.clump[q] = d.clump[i];
    slot_of_[i] = static_cast<std::int32_t>(q);
  }
}

void NeighborSearch::build(const Discs& d, const std::vector<Wall>& walls,
                           const PeriodicCell& cell, double skin, PairTopology& pairs,
                           WallTopology& wall_pairs) {
  const std::size_t n = d.size();
  bin(d, cell, skin);
  found_.clear();
  found_image_.clear();

  // One candidate range [q0, q1) of level L against disc i: every pair within the skin.
  auto scan = [&](std::vector<std::uint64_t>& found, std::vector<std::uint8_t>& found_image, std::size_t i, const Level& L,
                  std::int32_t q0, std::int32_t q1, bool fixed_i, std::int32_t clump_i, double xi, double yi,
                  double ri, double ei) __attribute__((always_inline)) {
    for (std::int32_t q = q0; q < q1; ++q) {
      const std::size_t qu = static_cast<std::size_t>(q);
      if (fixed_i && L.fixed1[qu]) continue;
      if (clump_i >= 0 && clump_i == L.clump[qu]) continue;  // one rigid body
      double dx = L.x[qu] - xi, dy = L.y[qu] - yi;
      int kx = 0, ky = 0;
      cell.minimum_image(dx, dy, kx, ky);
      dx += kx * cell.lx();
      dy += ky * cell.ly();
      const double cut = ri + L.r[qu] + skin;
      if (dx * dx + dy * dy >= cut * cut) continue;
      const std::size_t j = static_cast<std::size_t>(L.items[qu]);
      const std::uint64_t lo = std::min(i, j), hi = std::max(i, j);
      found.push_back(lo << 32 | hi);
      // Bit 7: listed only for the extra reach (its gap is beyond the skin).
      const double ej = L.extra[qu], base = cut - ei - ej;
      const std::uint8_t beyond = (ei > 0.0 || ej > 0.0) && dx * dx + dy * dy >= base * base ? 0x80 : 0;
      found_image.push_back(static_cast<std::uint8_t>((i < j ? image_code(kx, ky) : image_code(-kx, -ky)) | beyond));
    }
  };
  // The forward half of the 3 x 3 stencil: with the cell itself (the items after the disc), every
  // pair of one level is met exactly once (each offset's opposite is the other disc's forward one).
  constexpr int kForward[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  // Blocks of discs as OpenMP tasks: inside the step's parallel region (a rebuild runs in its
  // `single`) the waiting threads take them; elsewhere they run in turn. Each block keeps its own
  // finds; the CSR below sorts them, so the list is the same whatever ran where.
  const std::size_t blocks = std::max<std::size_t>(1, std::min<std::size_t>(64, n / 256));
  block_found_.resize(blocks);
  block_image_.resize(blocks);
#pragma omp taskloop grainsize(1) default(shared)
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    std::vector<std::uint64_t>& bf = block_found_[blk];
    std::vector<std::uint8_t>& bi = block_image_[blk];
    bf.clear();
    bi.clear();
  for (std::size_t i = blk * n / blocks; i < (blk + 1) * n / blocks; ++i) {
    const int a = level_of_[i];
    const double xi = d.x[i], yi = d.y[i], ri = reach_radius(d, i), ei = d.skin_extra[i];
    if (d.fixed[i] == kLostDisc) continue;
    const bool fixed_i = d.fixed[i] == 1;
    const std::int32_t clump_i = d.clump[i];
    for (std::size_t b = static_cast<std::size_t>(a); b < levels_.size(); ++b) {
      const Level& L = levels_[b];
      if (L.items.empty()) continue;
      if (static_cast<int>(b) == a && L.half) {
        const int c = cell_of_[i];
        const int cx = c % L.nx, cy = c / L.nx;
        scan(bf, bi, i, L, slot_of_[i] + 1, L.cell_start[static_cast<std::size_t>(c) + 1], fixed_i, clump_i, xi, yi, ri, ei);
        for (const auto& off : kForward) {
          int qx = cx + off[0], qy = cy + off[1];
          if (cell.px) qx = (qx + L.nx) % L.nx;
          else if (qx < 0 || qx >= L.nx) continue;
          if (cell.py) qy = (qy + L.ny) % L.ny;
          else if (qy < 0 || qy >= L.ny) continue;
          const std::size_t cc = static_cast<std::size_t>(qx + L.nx * qy);
          scan(bf, bi, i, L, L.cell_start[cc], L.cell_start[cc + 1], fixed_i, clump_i, xi, yi, ri, ei);
        }
        continue;
      }
      if (static_cast<int>(b) != a && !cell.px && !cell.py) {
        // A larger level's discs within reach of this one: the cells of that level that the
        // square of half-side r_i + r_max(L) + skin around it overlaps (at most 3 across, of
        // cells 2 r_max(L) + skin or coarser; the 3 x 3 stencil took 3 but at the grid's edges),
        // each row of them one run of items. The CSR below sorts the finds: the same lists. TPSA
        // model: this scan 0.89 s against 1.24 s over 30 cycles. The reach is widened by 1e-12 of
        // itself so that rounding cannot drop a pair at exactly the cut-off (the stencil had a
        // cell's margin); the distance test below decides.
        const double reach = (ri + L.rmax + skin) * (1.0 + 1e-12);
        auto at = [](double v, double o, double c, int nc) {
          return static_cast<int>(std::clamp(std::floor((v - o) / c), 0.0, static_cast<double>(nc - 1)));
        };
        const int x0 = at(xi - reach, L.ox, L.cx, L.nx), x1 = at(xi + reach, L.ox, L.cx, L.nx);
        const int y0 = at(yi - reach, L.oy, L.cy, L.ny), y1 = at(yi + reach, L.oy, L.cy, L.ny);
        for (int qy = y0; qy <= y1; ++qy) {
          const std::size_t c0 = static_cast<std::size_t>(x0 + L.nx * qy), c1 = static_cast<std::size_t>(x1 + L.nx * qy);
          scan(bf, bi, i, L, L.cell_start[c0], L.cell_start[c1 + 1], fixed_i, clump_i, xi, yi, ri, ei);
        }
        continue;
      }
      const int cx = static_cast<int>(std::clamp(std::floor((xi - L.ox) / L.cx), 0.0, static_cast<double>(L.nx - 1)));
      const int cy = static_cast<int>(std::clamp(std::floor((yi - L.oy) / L.cy), 0.0, static_cast<double>(L.ny - 1)));
      int sx[3], sy[3];
      const int kx_n = stencil(cx, L.nx, cell.px, sx);
      const int ky_n = stencil(cy, L.ny, cell.py, sy);
      for (int qy = 0; qy < ky_n; ++qy) {
        for (int qx = 0; qx < kx_n; ++qx) {
          const std::size_t c = static_cast<std::size_t>(sx[qx] + L.nx * sy[qy]);
          std::int32_t q0 = L.cell_start[c];
          const std::int32_t q1 = L.cell_start[c + 1];
          if (static_cast<int>(b) == a) {
            // Own level without a half stencil (a periodic grid under 3 cells across): the
            // pairs with a later disc only.
            for (std::int32_t q = q0; q < q1; ++q) {
              if (static_cast<std::size_t>(L.items[static_cast<std::size_t>(q)]) > i)
                scan(bf, bi, i, L, q, q + 1, fixed_i, clump_i, xi, yi, ri, ei);
            }
            continue;
          }
          scan(bf, bi, i, L, q0, q1, fixed_i, clump_i, xi, yi, ri, ei);
        }
      }
    }
  }
  }
  // CSR by the lower index, rows sorted by the higher one (deterministic order): a counting sort
  // of the blocks' finds by the lower index, then each short row sorted by the higher.
  pairs.row_start.assign(n + 1, 0);
  std::size_t total = 0;
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    total += block_found_[blk].size();
    for (std::uint64_t key : block_found_[blk]) ++pairs.row_start[(key >> 32) + 1];
  }
  std::partial_sum(pairs.row_start.begin(), pairs.row_start.end(), pairs.row_start.begin());
  found_.resize(total);
  found_image_.resize(total);
  order_.assign(pairs.row_start.begin(), pairs.row_start.end() - 1);  // fill positions
  for (std::size_t blk = 0; blk < blocks; ++blk)
    for (std::size_t k = 0; k < block_found_[blk].size(); ++k) {
      const std::uint64_t key = block_found_[blk][k];
      const std::size_t at = static_cast<std::size_t>(order_[static_cast<std::size_t>(key >> 32)]++);
      found_[at] = key;
      found_image_[at] = block_image_[blk][k];
    }
  pairs.j.resize(total);
  pairs.image.resize(total);
  pairs.beyond.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b0 = static_cast<std::size_t>(pairs.row_start[i]), b1 = static_cast<std::size_t>(pairs.row_start[i + 1]);
    // Insertion sort by the higher index (keys are unique; rows hold a few pairs).
    for (std::size_t k = b0 + 1; k < b1; ++k) {
      const std::uint64_t key = found_[k];
      const std::uint8_t im = found_image_[k];
      std::size_t m = k;
      for (; m > b0 && found_[m - 1] > key; --m) {
        found_[m] = found_[m - 1];
        found_image_[m] = found_image_[m - 1];
      }
      found_[m] = key;
      found_image_[m] = im;
    }
    for (std::size_t k = b0; k < b1; ++k) {
      pairs.j[k] = static_cast<std::int32_t>(found_[k] & 0xffffffffu);
      pairs.image[k] = found_image_[k] & 0x7f;
      pairs.beyond[k] = found_image_[k] >> 7;
    }
  }

  // Disc-wall candidates: walls are few, so test each against each disc's reach, after a test
  // of the wall's bounding box (most walls are far from most discs).
  // The walls are binned on a coarse grid over the discs: each wall in every cell its box,
  // grown by the largest reach (r_max + skin), overlaps; a disc tests the walls of its cell.
  wall_pairs.row_start.assign(n + 1, 0);
  wall_pairs.wall.clear();
  wall_pairs.beyond.clear();
  wall_box_.resize(walls.size());
  double reach = skin, xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    reach = std::max(reach, reach_radius(d, i) + skin);
    if (d.fixed[i] == kLostDisc) continue;
    xmin = std::min(xmin, d.x[i]);
    xmax = std::max(xmax, d.x[i]);
    ymin = std::min(ymin, d.y[i]);
    ymax = std::max(ymax, d.y[i]);
  }
  if (xmin > xmax) xmin = xmax = ymin = ymax = 0.0;  // every disc lost
  const int gx = n == 0 ? 1 : std::clamp(static_cast<int>((xmax - xmin) / (4.0 * reach)) + 1, 1, 256);
  const int gy = n == 0 ? 1 : std::clamp(static_cast<int>((ymax - ymin) / (4.0 * reach)) + 1, 1, 256);
  const double hx = n == 0 ? 1.0 : std::max((xmax - xmin) / gx, 1e-300), hy = n == 0 ? 1.0 : std::max((ymax - ymin) / gy, 1e-300);
  auto gcell = [&](double v, double lo, double h, int g) {
    return static_cast<int>(std::clamp(std::floor((v - lo) / h), 0.0, static_cast<double>(g - 1)));  // clamped before the cast
  };
  wall_cell_start_.assign(static_cast<std::size_t>(gx * gy) + 1, 0);
  wall_cells_.clear();
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      std::partial_sum(wall_cell_start_.begin(), wall_cell_start_.end(), wall_cell_start_.begin());
      wall_cells_.assign(static_cast<std::size_t>(wall_cell_start_.back()), 0);
      fill_wall_.assign(wall_cell_start_.begin(), wall_cell_start_.end() - 1);
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const Wall& W = walls[w];
      const WallBox B{std::min(W.p1.x, W.p2.x), std::max(W.p1.x, W.p2.x), std::min(W.p1.y, W.p2.y), std::max(W.p1.y, W.p2.y)};
      wall_box_[w] = B;
      if (B.xhi + reach < xmin || B.xlo - reach > xmax || B.yhi + reach < ymin || B.ylo - reach > ymax) continue;  // no disc can reach it
      const int x0 = gcell(B.xlo - reach, xmin, hx, gx), x1 = gcell(B.xhi + reach, xmin, hx, gx);
      const int y0 = gcell(B.ylo - reach, ymin, hy, gy), y1 = gcell(B.yhi + reach, ymin, hy, gy);
      for (int cy = y0; cy <= y1; ++cy)
        for (int cx = x0; cx <= x1; ++cx) {
          const std::size_t c = static_cast<std::size_t>(cx + gx * cy);
          if (pass == 0) ++wall_cell_start_[c + 1];
          else wall_cells_[static_cast<std::size_t>(fill_wall_[c]++)] = static_cast<std::int32_t>(w);
        }
    }
  }
  // Within a cell the walls are in index order: each disc's candidates come out in index order.
  for (std::size_t i = 0; i < n; ++i) {
    if (d.fixed[i] != 1 && d.fixed[i] != kLostDisc) {
      const double cut = reach_radius(d, i) + skin, base = d.radius[i] + skin, xi = d.x[i], yi = d.y[i];
      const std::size_t c = static_cast<std::size_t>(gcell(xi, xmin, hx, gx) + gx * gcell(yi, ymin, hy, gy));
      for (std::int32_t k = wall_cell_start_[c]; k < wall_cell_start_[c + 1]; ++k) {
        const std::size_t w = static_cast<std::size_t>(wall_cells_[static_cast<std::size_t>(k)]);
        const WallBox& B = wall_box_[w];
        if (xi < B.xlo - cut || xi > B.xhi + cut || yi < B.ylo - cut || yi > B.yhi + cut) continue;
        const double d2 = segment_distance2(xi, yi, walls[w]);
        if (d2 < cut * cut) {
          wall_pairs.wall.push_back(static_cast<std::int32_t>(w));
          wall_pairs.beyond.push_back(d2 >= base * base ? 1 : 0);
        }
      }
    }
    wall_pairs.row_start[i + 1] = static_cast<std::int32_t>(wall_pairs.wall.size());
  }
}

}  // namespace ts::dem
