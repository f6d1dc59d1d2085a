// The Verlet list must find exactly the pairs an O(N^2) search finds.
#include <catch2/catch.hpp>

#include <random>
#include <set>
#include <utility>

#include "dem/neighbor.hpp"

using namespace ts::dem;

namespace {

std::set<std::pair<int, int>> brute_force(const Discs& d, const PeriodicCell& cell, double skin) {
  std::set<std::pair<int, int>> out;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t j = i + 1; j < d.size(); ++j) {
      double dx = d.x[j] - d.x[i], dy = d.y[j] - d.y[i];
      int kx, ky;
      cell.minimum_image(dx, dy, kx, ky);
      dx += kx * cell.lx();
      dy += ky * cell.ly();
      const double cut = d.radius[i] + d.radius[j] + skin;
      if (dx * dx + dy * dy < cut * cut) out.emplace(static_cast<int>(i), static_cast<int>(j));
    }
  }
  return out;
}

Discs random_discs(std::size_t n, double box, double rmin, double ratio, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, box), logr(0.0, std::log(ratio));
  Discs d;
  for (std::size_t i = 0; i < n; ++i) {
    d.add(static_cast<std::int64_t>(i), pos(rng), pos(rng), rmin * std::exp(logr(rng)), 1.0, 0,
          false);
  }
  return d;
}

}  // namespace

TEST_CASE("neighbour list equals brute force, radius ratio 10", "[dem][neighbor]") {
  for (int periodic = 0; periodic < 2; ++periodic) {
    for (unsigned seed : {1u, 2u, 3u}) {
      Discs d = random_discs(1500, 1.0, 0.002, 10.0, seed);
      PeriodicCell cell;
      if (periodic) {
        cell.px = cell.py = true;
        cell.xhi = cell.yhi = 1.0;
      }
      const double skin = 0.003;
      NeighborSearch search;
      PairTopology pairs;
      WallTopology walls;
      search.build(d, {}, cell, skin, pairs, walls);
      CHECK(search.levels() >= 3);  // size classes 2 mm .. 20 mm span > 3 factors of two
      std::set<std::pair<int, int>> found;
      for (std::size_t i = 0; i < d.size(); ++i) {
        for (std::int32_t p = pairs.row_start[i]; p < pairs.row_start[i + 1]; ++p) {
          const int j = pairs.j[static_cast<std::size_t>(p)];
          CHECK(static_cast<int>(i) < j);
          found.emplace(static_cast<int>(i), j);
        }
      }
      CHECK(found.size() == pairs.size());  // no duplicates
      const auto expected = brute_force(d, cell, skin);
      CHECK(expected.size() > 500);
      CHECK(found == expected);
    }
  }
}

TEST_CASE("neighbour list: periodic cell only a few cells wide", "[dem][neighbor]") {
  // A cell two grid cells wide must not list a pair twice through the wrapped stencil.
  Discs d = random_discs(60, 0.1, 0.01, 1.5, 7);
  PeriodicCell cell;
  cell.px = cell.py = true;
  cell.xhi = cell.yhi = 0.1;
  NeighborSearch search;
  PairTopology pairs;
  WallTopology walls;
  search.build(d, {}, cell, 0.002, pairs, walls);
  std::set<std::pair<int, int>> found;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::int32_t p = pairs.row_start[i]; p < pairs.row_start[i + 1]; ++p) {
      found.emplace(static_cast<int>(i), pairs.j[static_cast<std::size_t>(p)]);
    }
  }
  CHECK(found.size() == pairs.size());
  CHECK(found == brute_force(d, cell, 0.002));
}
