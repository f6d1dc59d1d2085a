// Sample preparation: lifts compacted to the target bulk unit weight, then measured.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "dem/scene.hpp"
#include "dem/picture.hpp"
#include "dem/world.hpp"
#include "track/sample.hpp"

using namespace ts::track;

namespace {
SampleConfig small_box() {
  SampleConfig c;
  c.width = 0.3;  // two 50 mm lifts in a 300 mm box keep the test short
  c.height = 0.1;
  c.seed = 3;
  c.threads = 1;  // results do not depend on it; keeps parallel ctest runs from oversubscribing
  return c;
}

// The issue-16 acceptance: an 800 mm wide sample of three 50 mm lifts (the TPSA width, fewer
// lifts to keep the test short) is a level, compacted layer. Limits as the issue states them:
// surface range (highest minus lowest column top, columns of about one d50, one d50 from the
// walls left out) at most one d50; unit weight over the mean surface within 5 % of the target;
// the plate that compacted the last lift bears on more than a handful of grains.
void check_prepared(const SampleConfig& c, const SampleReport& r, const ts::dem::World& w) {
  REQUIRE(r.layers.size() == 3);
  INFO("surface " << r.surface.min << " / " << r.surface.mean << " / " << r.surface.max << " m, range away from the walls "
                  << r.surface.inner_range() << " m; unit weight over the mean surface " << r.unit_weight_mean_surface
                  << "; plate grains " << r.plate_grains << "; " << r.not_prepared);
  CHECK(r.surface.inner_range() <= r.d50_target);
  CHECK(r.unit_weight_mean_surface == Approx(c.unit_weight).epsilon(0.05));
  CHECK(r.plate_grains > 5);
  CHECK(r.prepared);
  // The mean surface is the mean of the column tops (surface_profile's definition), and the
  // unit weight over it is g M / (W h_mean) with the mass of every disc.
  double m = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) m += w.discs.mass[i];
  CHECK(m == Approx(r.total_mass).epsilon(1e-9));
  double mean = 0.0;
  for (double t : r.surface.top) mean += t;
  mean /= static_cast<double>(r.surface.top.size());
  CHECK(r.surface.mean == Approx(mean).epsilon(1e-12));
  CHECK(r.unit_weight_mean_surface == Approx(c.gravity * m / (c.width * mean)).epsilon(1e-9));
  // Porosity on outline areas: n = 1 - sum(A_outline) / (W h_mean).
  double solid = 0.0;
  for (const FilledGrain& f : r.filled) solid += f.outline_area;
  CHECK(r.porosity_mean_surface == Approx(1.0 - solid / (c.width * r.surface.mean)).epsilon(1e-9));
  // Every lift reports its surface, and the profile rises lift by lift.
  for (std::size_t k = 1; k < r.layers.size(); ++k) CHECK(r.layers[k].surface_mean > r.layers[k - 1].surface_mean);
}

SampleConfig tpsa_width() {
  SampleConfig c;
  c.width = 0.8;
  c.height = 0.15;
  c.seed = 1;
  c.threads = 1;
  return c;
}
}  // namespace

TEST_CASE("an 800 mm wide bonded sample of three lifts is a level layer at the target unit weight", "[sample]") {
  const SampleConfig c = tpsa_width();
  ts::dem::World w;
  const SampleReport r = prepare_sample(c, w);
  check_prepared(c, r, w);
  // Each grain is one connected cluster: at least (discs - 1) bonds per grain.
  CHECK(r.bonds >= r.discs - r.grains.size());
  // The written scene loads and holds the same sample.
  const std::string dir = (std::filesystem::temp_directory_path() / "ts_sample_test").string();
  write_sample(dir, c, w, r);
  ts::dem::Scene s = ts::dem::load_scene(dir + "/sample.toml");
  CHECK(s.world.discs.size() == w.discs.size());
  CHECK(s.world.bonds.size() == w.bonds.intact());
  double m2 = 0.0;
  for (std::size_t i = 0; i < s.world.discs.size(); ++i) m2 += s.world.discs.mass[i];
  CHECK(m2 == Approx(r.total_mass).epsilon(1e-12));
}

TEST_CASE("an 800 mm wide clumped sample (rigid grains) of three lifts is a level layer too", "[sample]") {
  SampleConfig c = tpsa_width();
  c.kind = GrainKind::Clumped;
  ts::dem::World w;
  const SampleReport r = prepare_sample(c, w);
  CHECK(w.clumps.size() == r.grains.size());
  CHECK(w.bonds.size() == 0);
  check_prepared(c, r, w);
}

TEST_CASE("the surface profile: column tops of a hand-made surface", "[sample]") {
  // Discs of radius 10 mm at known places in a 400 mm box, d50 = 100 mm: four columns of
  // 100 mm; column tops are y + r of the highest disc whose centre lies in the column.
  ts::dem::World w;
  const double r = 0.01;
  const double xs[] = {0.05, 0.06, 0.15, 0.25, 0.35, 0.399};
  const double ys[] = {0.02, 0.05, 0.03, 0.01, 0.04, 0.09};
  for (int k = 0; k < 6; ++k) w.discs.add(k + 1, xs[k], ys[k], r, 1.0, 0, false);
  const SurfaceProfile p = surface_profile(w, 0.4, 0.1);
  REQUIRE(p.top.size() == 4);
  CHECK(p.column == Approx(0.1));
  CHECK(p.top[0] == Approx(0.06));
  CHECK(p.top[1] == Approx(0.04));
  CHECK(p.top[2] == Approx(0.02));
  CHECK(p.top[3] == Approx(0.10));
  CHECK(p.min == Approx(0.02));
  CHECK(p.max == Approx(0.10));
  CHECK(p.mean == Approx((0.06 + 0.04 + 0.02 + 0.10) / 4.0));
  // Away from the walls (one d50 = one column each side): columns 1 and 2 only.
  CHECK(p.inner_min == Approx(0.02));
  CHECK(p.inner_max == Approx(0.04));
  CHECK(p.inner_range() == Approx(0.02));
}

TEST_CASE("the picture holds a disc per disc, a line per wall and force lines on request", "[sample]") {
  ts::dem::World w;
  w.materials.push_back({});
  w.discs.add(1, 0.0, 0.0099, 0.01, 1.0, 0, false);  // each overlaps the base by 0.1 mm
  w.discs.add(2, 0.0195, 0.0099, 0.01, 1.0, 0, false);  // and the other disc by 0.5 mm
  w.discs.grain[0] = 1;
  w.discs.grain[1] = 2;
  ts::dem::Wall base;
  base.id = 1;
  base.p1 = {-0.1, 0.0};
  base.p2 = {0.1, 0.0};
  w.walls.push_back(base);
  w.initialize();
  auto count = [](const std::string& s, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
    return n;
  };
  const std::string plain = ts::dem::picture_svg(w);
  CHECK(count(plain, "<circle") == 2);
  CHECK(count(plain, "<line") == 1);
  ts::dem::PictureOptions o;
  o.forces = true;
  const std::string forces = ts::dem::picture_svg(w, o);
  // The disc-disc contact and the two disc-base contacts: three force lines besides the wall.
  CHECK(count(forces, "<line") == 1 + w.contacts().size());
  CHECK(w.contacts().size() == 3);
  // Two grains, two colours.
  CHECK(plain.find("hsl(137.5") != std::string::npos);
  CHECK(plain.find("hsl(275.0") != std::string::npos);
}

TEST_CASE("a press that stops above its target says so", "[sample]") {
  SampleConfig c = small_box();
  c.height = 0.05;                 // one lift
  c.max_compaction_stress = 50.0;  // Pa: far below what the lift resists
  c.compaction_cycles = 3;
  ts::dem::World w;
  const SampleReport r = prepare_sample(c, w);
  REQUIRE(r.layers.size() == 1);
  const LayerReport& L = r.layers[0];
  CHECK_FALSE(L.reached);
  CHECK(L.stalled_presses == L.presses);
  CHECK(L.presses >= 1);
  CHECK(L.presses <= 3);
  CHECK(L.compacted_top > L.target_top);
}

TEST_CASE("sample settings are validated with the key named", "[sample]") {
  SampleConfig c = small_box();
  c.layer = 0.0;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("sample.layer"));
  c = small_box();
  c.grain_density = 1000.0;  // 15.3 kN/m^3 bulk would need grains denser than 1560 kg/m^3
  CHECK_THROWS_WITH(validate(c), Catch::Contains("sample.unit_weight"));
  c = small_box();
  c.width = 0.05;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("psd.sieve_mm"));
  c = small_box();
  c.surface_range_d50 = 0.0;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("preparation.surface_range_d50"));
  c = small_box();
  c.mass_scaling_dt = -1.0;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("preparation.mass_scaling_dt"));
}
