// The Verlet list must find exactly the pairs an O(N^2) search finds.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "dem/neighbor.hpp"

using namespace ts::dem;

namespace {

// Every pair within the skin (grown by the discs' skin_extra), by the rules of neighbor.hpp (no two fixed discs, none inside one
// clump), with the image code that takes the second disc to the shortest image.
std::map<std::pair<int, int>, int> brute_force_images(const Discs& d, const PeriodicCell& cell, double skin) {
  std::map<std::pair<int, int>, int> out;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t j = i + 1; j < d.size(); ++j) {
      if (d.fixed[i] == 1 && d.fixed[j] == 1) continue;
      if (d.clump[i] >= 0 && d.clump[i] == d.clump[j]) continue;
      double dx = d.x[j] - d.x[i], dy = d.y[j] - d.y[i];
      int kx, ky;
      cell.minimum_image(dx, dy, kx, ky);
      dx += kx * cell.lx();
      dy += ky * cell.ly();
      const double cut = d.radius[i] + d.radius[j] + skin + d.skin_extra[i] + d.skin_extra[j];  // extras: 0 but where a test sets them
      if (dx * dx + dy * dy < cut * cut) out[{static_cast<int>(i), static_cast<int>(j)}] = image_code(kx, ky);
    }
  }
  return out;
}

std::set<std::pair<int, int>> brute_force(const Discs& d, const PeriodicCell& cell, double skin) {
  std::set<std::pair<int, int>> out;
  for (const auto& [pair, image] : brute_force_images(d, cell, skin)) out.insert(pair);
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

TEST_CASE("neighbour list: images, fixed and clumped discs, and wall candidates equal brute force", "[dem][neighbor]") {
  // The rules of the broad phase (neighbor.hpp): no pair of two fixed discs, none inside one
  // clump; a periodic pair's image code takes the second disc to the shortest image; a wall is
  // listed for every free disc within its reach of the segment, in wall order.
  for (unsigned seed : {11u, 12u}) {
    for (int periodic = 0; periodic < 2; ++periodic) {
      Discs d = random_discs(1200, 1.0, 0.003, 6.0, seed);
      std::mt19937 rng(seed);
      for (std::size_t i = 0; i < d.size(); ++i) {
        if (rng() % 7 == 0) d.fixed[i] = 1;
        if (rng() % 5 == 0) d.clump[i] = static_cast<std::int32_t>(rng() % 40);
      }
      PeriodicCell cell;
      if (periodic) {
        cell.px = true;  // periodic in x only: the y walls bound it
        cell.xhi = 1.0;
      }
      std::vector<Wall> walls;
      std::uniform_real_distribution<double> u(-0.1, 1.1);
      for (int w = 0; w < 30; ++w) {
        Wall W;
        W.id = w;
        W.p1 = {u(rng), u(rng)};
        // Short and long, every orientation; two axis-aligned ones spanning the box.
        W.p2 = w == 0 ? Vec2{1.2, W.p1.y} : w == 1 ? Vec2{W.p1.x, -0.2} : Vec2{W.p1.x + 0.3 * (u(rng) - 0.5), W.p1.y + 0.3 * (u(rng) - 0.5)};
        walls.push_back(W);
      }
      const double skin = 0.004;
      NeighborSearch search;
      PairTopology pairs;
      WallTopology wall_pairs;
      search.build(d, walls, cell, skin, pairs, wall_pairs);
      const std::map<std::pair<int, int>, int> expected_image = brute_force_images(d, cell, skin);
      const std::set<std::pair<int, int>> expected = brute_force(d, cell, skin);
      std::set<std::pair<int, int>> found;
      for (std::size_t i = 0; i < d.size(); ++i)
        for (std::int32_t p = pairs.row_start[i]; p < pairs.row_start[i + 1]; ++p) {
          const auto pu = static_cast<std::size_t>(p);
          if (p > pairs.row_start[i]) CHECK(pairs.j[pu - 1] < pairs.j[pu]);  // rows sorted
          found.emplace(static_cast<int>(i), pairs.j[pu]);
          const auto e = expected_image.find({static_cast<int>(i), pairs.j[pu]});
          CHECK((e != expected_image.end() && static_cast<int>(pairs.image[pu]) == e->second));
        }
      CHECK(found.size() == pairs.size());
      CHECK(found == expected);
      CHECK(expected.size() > 300);
      // Walls: brute force over every wall, the segment's distance (closest point clamped).
      std::size_t listed = 0;
      for (std::size_t i = 0; i < d.size(); ++i) {
        std::vector<std::int32_t> want;
        for (std::size_t w = 0; w < walls.size() && d.fixed[i] != 1; ++w) {
          const Wall& W = walls[w];
          const double ex = W.p2.x - W.p1.x, ey = W.p2.y - W.p1.y;
          const double t = std::clamp(((d.x[i] - W.p1.x) * ex + (d.y[i] - W.p1.y) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
          const double qx = W.p1.x + t * ex - d.x[i], qy = W.p1.y + t * ey - d.y[i];
          const double cut = d.radius[i] + skin;
          if (qx * qx + qy * qy < cut * cut) want.push_back(static_cast<std::int32_t>(w));
        }
        const std::vector<std::int32_t> got(wall_pairs.wall.begin() + wall_pairs.row_start[i], wall_pairs.wall.begin() + wall_pairs.row_start[i + 1]);
        CHECK(got == want);
        listed += want.size();
      }
      CHECK(listed > 50);
    }
  }
}

TEST_CASE("neighbour list: a disc's extra reach lists its pairs and walls that much further, flagged beyond the skin", "[dem][neighbor][adaptive]") {
  // Discs::skin_extra (SolverSettings::adaptive_skin): a pair is listed to a gap of skin + both
  // extras, a disc-wall pair to skin + the disc's; `beyond` marks the ones past the skin alone.
  for (unsigned seed : {21u, 22u, 23u}) {
    for (int periodic = 0; periodic < 2; ++periodic) {
      Discs d = random_discs(1200, 1.0, 0.003, 6.0, seed);
      std::mt19937 rng(seed);
      const double skin = 0.004;
      std::uniform_real_distribution<double> ext(0.0, 3.0 * skin);
      for (std::size_t i = 0; i < d.size(); ++i) {
        if (rng() % 4 == 0) d.skin_extra[i] = ext(rng);
        if (rng() % 11 == 0) d.fixed[i] = 1;
      }
      PeriodicCell cell;
      if (periodic) {
        cell.px = true;
        cell.xhi = 1.0;
      }
      std::vector<Wall> walls;
      std::uniform_real_distribution<double> u(-0.1, 1.1);
      for (int w = 0; w < 80; ++w) {
        Wall W;
        W.id = w;
        W.p1 = {u(rng), u(rng)};
        W.p2 = {W.p1.x + 0.3 * (u(rng) - 0.5), W.p1.y + 0.3 * (u(rng) - 0.5)};
        walls.push_back(W);
      }
      NeighborSearch search;
      PairTopology pairs;
      WallTopology wall_pairs;
      search.build(d, walls, cell, skin, pairs, wall_pairs);
      REQUIRE(pairs.beyond.size() == pairs.size());
      REQUIRE(wall_pairs.beyond.size() == wall_pairs.size());
      const auto expected = brute_force_images(d, cell, skin);
      std::set<std::pair<int, int>> found;
      std::size_t beyond = 0;
      for (std::size_t i = 0; i < d.size(); ++i)
        for (std::int32_t p = pairs.row_start[i]; p < pairs.row_start[i + 1]; ++p) {
          const auto pu = static_cast<std::size_t>(p);
          const int j = pairs.j[pu];
          found.emplace(static_cast<int>(i), j);
          const auto e = expected.find({static_cast<int>(i), j});
          REQUIRE(e != expected.end());
          CHECK(static_cast<int>(pairs.image[pu]) == e->second);
          // Beyond the skin: the gap at the pair's image exceeds it.
          double dx = d.x[static_cast<std::size_t>(j)] - d.x[i], dy = d.y[static_cast<std::size_t>(j)] - d.y[i];
          int kx, ky;
          cell.minimum_image(dx, dy, kx, ky);
          dx += kx * cell.lx();
          dy += ky * cell.ly();
          const double base = d.radius[i] + d.radius[static_cast<std::size_t>(j)] + skin;
          // A pair within rounding of the skin's gap may go either way (the search sums the
          // reach radii and takes the extras off in its own order): not checked.
          const double d2 = dx * dx + dy * dy;
          if (std::abs(d2 - base * base) > 1e-12 * base * base) CHECK(pairs.beyond[pu] == (d2 >= base * base ? 1 : 0));
          beyond += pairs.beyond[pu];
        }
      std::set<std::pair<int, int>> want;
      for (const auto& [pair, image] : expected) want.insert(pair);
      CHECK(found == want);
      CHECK(beyond > 50);  // the extras listed pairs the skin alone would not
      std::size_t wall_beyond = 0;
      for (std::size_t i = 0; i < d.size(); ++i) {
        std::vector<std::int32_t> want_w;
        std::vector<std::uint8_t> want_b;
        for (std::size_t w = 0; w < walls.size() && d.fixed[i] != 1; ++w) {
          const Wall& W = walls[w];
          const double ex = W.p2.x - W.p1.x, ey = W.p2.y - W.p1.y;
          const double t = std::clamp(((d.x[i] - W.p1.x) * ex + (d.y[i] - W.p1.y) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
          const double qx = W.p1.x + t * ex - d.x[i], qy = W.p1.y + t * ey - d.y[i];
          const double cut = d.radius[i] + skin + d.skin_extra[i], base = d.radius[i] + skin;
          if (qx * qx + qy * qy < cut * cut) {
            want_w.push_back(static_cast<std::int32_t>(w));
            want_b.push_back(qx * qx + qy * qy >= base * base ? 1 : 0);
          }
        }
        const auto r0 = wall_pairs.row_start[i], r1 = wall_pairs.row_start[i + 1];
        CHECK(std::vector<std::int32_t>(wall_pairs.wall.begin() + r0, wall_pairs.wall.begin() + r1) == want_w);
        CHECK(std::vector<std::uint8_t>(wall_pairs.beyond.begin() + r0, wall_pairs.beyond.begin() + r1) == want_b);
        for (auto b : want_b) wall_beyond += b;
      }
      CHECK(wall_beyond > 5);
    }
  }
}
