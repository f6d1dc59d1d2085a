// Sample preparation: lifts compacted to the target bulk unit weight, then measured.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "dem/scene.hpp"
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
}  // namespace

TEST_CASE("a bonded sample reaches its target unit weight within 3 %", "[sample]") {
  SampleConfig c = small_box();
  ts::dem::World w;
  const SampleReport r = prepare_sample(c, w);
  REQUIRE(r.layers.size() == 2);
  for (const LayerReport& L : r.layers) {
    INFO("lift " << L.layer);
    CHECK(L.reached);
    CHECK(L.settled);
  }
  // Measured by a probe plate lowered onto the surface after release (the lab's way: mass over
  // compacted volume), not the plate's compaction target.
  CHECK(r.unit_weight == Approx(c.unit_weight).epsilon(0.03));
  // Porosity counted on outline areas directly: n = 1 - sum(A_outline) / (width x height).
  double solid = 0.0;
  for (const FilledGrain& f : r.filled) solid += f.outline_area;
  CHECK(r.porosity == Approx(1.0 - solid / (c.width * r.surface_height)).epsilon(1e-9));
  // Each grain is one connected cluster: at least (discs - 1) bonds per grain.
  CHECK(r.bonds >= r.discs - r.grains.size());
  // Mass is conserved: discs carry their grains' outline mass.
  double m = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) m += w.discs.mass[i];
  CHECK(m == Approx(r.total_mass).epsilon(1e-9));

  // The written scene loads and holds the same sample.
  const std::string dir = (std::filesystem::temp_directory_path() / "ts_sample_test").string();
  write_sample(dir, c, w, r);
  ts::dem::Scene s = ts::dem::load_scene(dir + "/sample.toml");
  CHECK(s.world.discs.size() == w.discs.size());
  CHECK(s.world.bonds.size() == w.bonds.intact());
  double m2 = 0.0;
  for (std::size_t i = 0; i < s.world.discs.size(); ++i) m2 += s.world.discs.mass[i];
  CHECK(m2 == Approx(m).epsilon(1e-12));
}

TEST_CASE("a clumped sample (rigid grains) is prepared the same way", "[sample]") {
  SampleConfig c = small_box();
  c.kind = GrainKind::Clumped;
  c.width = 0.4;
  ts::dem::World w;
  const SampleReport r = prepare_sample(c, w);
  CHECK(w.clumps.size() == r.grains.size());
  CHECK(w.bonds.size() == 0);
  CHECK(r.unit_weight == Approx(c.unit_weight).epsilon(0.03));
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
}
