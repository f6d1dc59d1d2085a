// Grain outlines, disc filling and the sieve-table size distribution.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "track/grains.hpp"

using namespace ts::track;

TEST_CASE("polygon geometry against closed forms", "[grains]") {
  // Right triangle with legs 3 and 4: area 6, centroid (1, 4/3), minimum width = the altitude
  // on the hypotenuse = 3*4/5 = 2.4, longest chord = hypotenuse 5.
  Polygon t{{{0, 0}, {3, 0}, {0, 4}}};
  CHECK(t.area() == Approx(6.0).epsilon(1e-12));
  CHECK(t.centroid().x == Approx(1.0).epsilon(1e-12));
  CHECK(t.centroid().y == Approx(4.0 / 3.0).epsilon(1e-12));
  CHECK(t.min_width() == Approx(2.4).epsilon(1e-12));
  CHECK(t.max_length() == Approx(5.0).epsilon(1e-12));
  CHECK(t.contains({0.5, 0.5}));
  CHECK_FALSE(t.contains({2.9, 3.9}));
  // Rectangle 2 x 1 rotated by 30 degrees: width stays 1, area 2.
  Polygon r = Polygon{{{0, 0}, {2, 0}, {2, 1}, {0, 1}}}.transformed(1.0, M_PI / 6, {5, 5});
  CHECK(r.min_width() == Approx(1.0).epsilon(1e-12));
  CHECK(r.area() == Approx(2.0).epsilon(1e-12));
  CHECK(r.boundary_distance({5 + std::cos(M_PI / 6) - 0.5 * std::sin(M_PI / 6),
                             5 + std::sin(M_PI / 6) + 0.5 * std::cos(M_PI / 6)}) ==
        Approx(0.5).epsilon(1e-12));  // the centre is half the width from the long sides
}

TEST_CASE("the template library: unit width, centred, angular and elongated", "[grains]") {
  const auto& lib = grain_library();
  REQUIRE(lib.size() >= 6);
  for (const GrainTemplate& g : lib) {
    INFO(g.name);
    CHECK(g.outline.min_width() == Approx(1.0).epsilon(1e-9));
    CHECK(std::fabs(g.outline.centroid().x) < 1e-9);
    CHECK(std::fabs(g.outline.centroid().y) < 1e-9);
    CHECK(g.outline.area() > 0.0);  // counter-clockwise
    // Feret length / width: the library's documented range is 1.25-2.4 (offline/track/README.md),
    // inside AS 2758.7's 3:1 limit on misshapen particles.
    const double elongation = g.outline.max_length() / g.outline.min_width();
    CHECK(elongation >= 1.25);
    CHECK(elongation <= 2.4);
  }
  CHECK(template_index("wedge") == 1);
  CHECK_THROWS_WITH(template_index("sphere"), Catch::Contains("unknown grain template"));
}

TEST_CASE("disc filling: inside, disjoint, connected, within the radius range", "[grains]") {
  FillSettings st;
  for (const GrainTemplate& g : grain_library()) {
    for (double size : {0.02, 0.038, 0.06}) {
      INFO(g.name << " size " << size);
      const Polygon p = g.outline.transformed(size, 0.7, {0.0, 0.0});
      const FilledGrain f = fill_grain(p, st);
      REQUIRE(f.discs.size() >= 3);
      double area = 0.0;
      for (std::size_t a = 0; a < f.discs.size(); ++a) {
        const Circle& d = f.discs[a];
        area += M_PI * d.r * d.r;
        CHECK(d.r >= st.r_min * (1 - 1e-12));
        CHECK(d.r <= st.r_max * (1 + 1e-12));
        CHECK(p.contains({d.x, d.y}));
        CHECK(p.boundary_distance({d.x, d.y}) >= d.r * (1 - 1e-9));
        for (std::size_t b = a + 1; b < f.discs.size(); ++b) {
          const Circle& e = f.discs[b];
          CHECK(std::hypot(d.x - e.x, d.y - e.y) >= (d.r + e.r) * (1 - 1e-9));
        }
      }
      CHECK(area == Approx(f.disc_area).epsilon(1e-12));
      // The coverage the README states for these templates (55-80 %): a fill that leaves
      // corners or edges empty drops below it.
      CHECK(f.disc_area / f.outline_area > 0.55);
      // Connected: every disc reachable through gaps within the touch tolerance.
      std::vector<int> seen(f.discs.size(), 0);
      std::vector<std::size_t> stack{0};
      seen[0] = 1;
      while (!stack.empty()) {
        const std::size_t a = stack.back();
        stack.pop_back();
        for (std::size_t b = 0; b < f.discs.size(); ++b) {
          const double gap = std::hypot(f.discs[a].x - f.discs[b].x, f.discs[a].y - f.discs[b].y) -
                             f.discs[a].r - f.discs[b].r;
          if (!seen[b] && gap <= 1.01 * f.touch_tolerance) {
            seen[b] = 1;
            stack.push_back(b);
          }
        }
      }
      for (int s : seen) CHECK(s == 1);
    }
  }
  Polygon tiny = grain_library()[0].outline.transformed(0.003, 0.0, {0, 0});
  CHECK_THROWS_WITH(fill_grain(tiny, st), Catch::Contains("grain too small"));
}

TEST_CASE("sieve table: interpolation and validation", "[grains]") {
  const SieveTable t = default_ballast_gradation();
  REQUIRE_NOTHROW(t.validate());
  // The seed paper's ballast: d50 = 38 mm (Ngo et al. 2018, section 2); the default curve is
  // log-linear between sieves, so d50 = 37.5 (53/37.5)^((0.50-0.48)/(0.90-0.48)) = 38.12 mm.
  CHECK(t.size_at(0.5) == Approx(38.0e-3).epsilon(0.01));
  for (std::size_t k = 0; k < t.size.size(); ++k) CHECK(t.passing_at(t.size[k]) == Approx(t.passing[k]));
  CHECK(t.size_at(t.passing_at(0.045)) == Approx(0.045).epsilon(1e-12));
  SieveTable bad = t;
  bad.passing[2] = 0.01;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("must not decrease"));
  bad = t;
  bad.passing.back() = 0.95;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("100 %"));
  bad = t;
  std::swap(bad.size[0], bad.size[1]);
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("ascending"));
}

TEST_CASE("drawn grains reproduce the sieve table: d50 within 5 %", "[grains]") {
  const SieveTable t = default_ballast_gradation();
  std::vector<std::size_t> all(grain_library().size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  // A TPSA-sized sample: 0.8 m x 0.3 m at 15.3 kN/m^3 (about 37 kg per metre, ~100 grains),
  // and a large one; several seeds each.
  for (double mass : {1560.0 * 0.8 * 0.3, 2000.0}) {
    for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
      std::mt19937_64 rng(seed);
      const auto grains = draw_grains(t, mass, 2650.0, all, rng);
      double total = 0.0;
      for (const GrainSpec& g : grains) total += g.mass;
      INFO("mass " << mass << " seed " << seed << " grains " << grains.size());
      // draw_grains takes a grain only while that leaves its interval nearer its share and
      // carries the remainder on, so the total misses the target by at most half the heaviest
      // possible grain of the last interval: rho * max template area * d_max^2 / 2.
      double area_max = 0.0;
      for (const GrainTemplate& g : grain_library()) area_max = std::max(area_max, g.outline.area());
      auto heaviest = [&](double d) { return 2650.0 * area_max * d * d; };
      CHECK(std::fabs(total - mass) <= 0.5 * heaviest(t.size.back()));
      // Issue 3: a generated sample matches its target d50 within 5 %.
      CHECK(mass_median_size(grains) == Approx(t.size_at(0.5)).epsilon(0.05));
      if (mass > 1000.0) {
        // Below sieve k the drawn mass misses its share by the carried remainder (at most half
        // the heaviest grain of size size[k]); the fraction also divides by the drawn total.
        for (std::size_t k = 0; k < t.size.size(); ++k) {
          const double bound = (0.5 * heaviest(t.size[k]) + std::fabs(total - mass)) / total;
          CHECK(std::fabs(mass_passing(grains, t.size[k]) - t.passing[k]) <= bound + 1e-12);
        }
      }
    }
  }
}
