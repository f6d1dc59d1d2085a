// Broad phase: a Verlet list with a skin, built on one uniform grid per size class (a
// hierarchical grid after Ogarko & Luding 2012, Comput. Phys. Commun. 183:931). A disc of class
// a searches only grids of classes b >= a, with cell size 2 r_max(b) + skin, so a 3 x 3 cell
// stencil suffices and small discs never scan cells sized for the largest ones. The search knows
// nothing of forces: it outputs which pairs to test, with their periodic image.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/discs.hpp"
#include "dem/periodic.hpp"
#include "dem/walls.hpp"

namespace ts::dem {

// Image code of a pair: (kx + 1) + 3 (ky + 1); the second disc is seen at x_j + kx lx, y_j + ky ly.
inline std::uint8_t image_code(int kx, int ky) {
  return static_cast<std::uint8_t>((kx + 1) + 3 * (ky + 1));
}

// Half list in CSR form: pairs (i, j[p]) for p in [row_start[i], row_start[i+1]), i < j within
// each stored pair's index order, rows sorted by j.
struct PairTopology {
  std::vector<std::int32_t> row_start;
  std::vector<std::int32_t> j;
  std::vector<std::uint8_t> image;
  // 1 where the pair is listed only for a disc's extra reach (Discs::skin_extra): its gap is
  // beyond the skin. Set by each build (empty after a checkpoint load until the next one).
  std::vector<std::uint8_t> beyond;
  std::size_t size() const { return j.size(); }
};

// Disc-wall candidates in CSR form by disc.
struct WallTopology {
  std::vector<std::int32_t> row_start;
  std::vector<std::int32_t> wall;
  std::vector<std::uint8_t> beyond;  // as PairTopology::beyond
  std::size_t size() const { return wall.size(); }
};

class NeighborSearch {
 public:
  // Lists every pair whose gap is below `skin` (and every disc-wall pair likewise), the gap of
  // a pair grown by both discs' Discs::skin_extra (a wall pair's by the disc's): a disc's
  // extra reach acts as a larger radius in the search.
  // Fixed-fixed pairs are skipped (neither moves in response), and so are pairs inside one
  // rigid clump.
  void build(const Discs& discs, const std::vector<Wall>& walls, const PeriodicCell& cell,
             double skin, PairTopology& pairs, WallTopology& wall_pairs);

  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  struct Level {
    double rmax = 0.0;
    double ox = 0.0, oy = 0.0, cx = 1.0, cy = 1.0;  // origin and cell size
    int nx = 1, ny = 1;
    std::vector<std::int32_t> cell_start;  // nx * ny + 1
    std::vector<std::int32_t> items;       // disc indices sorted by cell
    // The items' positions, radii, "fixed" flags and clumps, in the items' order: the search
    // scans a cell's candidates contiguously instead of gathering them from the disc arrays.
    std::vector<double> x, y, r;  // r: the search radius, radius + skin_extra
    std::vector<double> extra;      // skin_extra
    std::vector<std::uint8_t> fixed1;      // fixed == 1 (fixed-fixed pairs are skipped)
    std::vector<std::int32_t> clump;
    bool half = false;  // a half stencil serves this level's own pairs (no wrap onto itself)
  };
  void bin(const Discs& discs, const PeriodicCell& cell, double skin);

  std::vector<Level> levels_;
  std::vector<std::int32_t> level_of_;
  std::vector<std::int32_t> cell_of_;
  std::vector<std::int32_t> slot_of_;  // a disc's place in its level's items
  std::vector<std::vector<std::int32_t>> fill_;
  struct WallBox {
    double xlo, xhi, ylo, yhi;
  };
  std::vector<WallBox> wall_box_;
  std::vector<std::int32_t> wall_cell_start_, wall_cells_, fill_wall_;  // walls binned by cell
  std::vector<std::uint64_t> found_;  // (lo << 32 | hi) found in this build
  std::vector<std::uint8_t> found_image_;
  std::vector<std::vector<std::uint64_t>> block_found_;  // per task block of discs
  std::vector<std::vector<std::uint8_t>> block_image_;
  std::vector<std::int32_t> order_;
};

}  // namespace ts::dem
