// Campaign plans: the Latin hypercube's defining property, the grid's expansion, the case
// configs, and plans that must be refused naming their key.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <catch2/catch.hpp>

#include "campaign/plan.hpp"
#include "common/input.hpp"
#include "sim/track_config.hpp"

namespace fs = std::filesystem;
using namespace ts::campaign;

namespace {

struct Dir {
  fs::path p;
  Dir() : p(fs::temp_directory_path() / ("ts_plan_" + std::to_string(::getpid()))) {
    fs::remove_all(p);
    fs::create_directories(p);
    write("track.toml", "sample = \"s/sample.toml\"\n[load]\nstress_max = 420e3\ncycles = 8\n");
    write("sample.toml", "[sample]\nwidth = 0.4\nheight = 0.1\nseed = 3\n");
    write("s/sample.toml", "# a prepared sample (only its existence is checked here)\n");
  }
  ~Dir() { fs::remove_all(p); }
  void write(const std::string& name, const std::string& text) const {
    fs::create_directories((p / name).parent_path());
    std::ofstream(p / name) << text;
  }
  Plan plan(const std::string& text) const {
    write("plan.toml", text);
    return load_plan((p / "plan.toml").string());
  }
};

double num(const Value& v) { return std::holds_alternative<double>(v) ? std::get<double>(v) : static_cast<double>(std::get<std::int64_t>(v)); }

}  // namespace

TEST_CASE("a Latin hypercube puts exactly one point in each stratum of each dimension", "[plan]") {
  // McKay, Beckman & Conover (1979): n points, each coordinate's n equal strata hit once.
  for (const auto& [n, dims, seed] : {std::tuple{1, 1, 1ULL}, std::tuple{7, 3, 1ULL}, std::tuple{20, 5, 42ULL}, std::tuple{64, 2, 7ULL}}) {
    const auto u = latin_hypercube(n, static_cast<std::size_t>(dims), seed);
    REQUIRE(u.size() == static_cast<std::size_t>(n));
    for (int d = 0; d < dims; ++d) {
      std::set<int> strata;
      for (const auto& x : u) {
        REQUIRE(x[static_cast<std::size_t>(d)] >= 0.0);
        REQUIRE(x[static_cast<std::size_t>(d)] < 1.0);
        strata.insert(static_cast<int>(std::floor(x[static_cast<std::size_t>(d)] * n)));
      }
      CHECK(strata.size() == static_cast<std::size_t>(n));
    }
  }
  CHECK(latin_hypercube(10, 3, 5) == latin_hypercube(10, 3, 5));  // seeded: reproducible
  CHECK(latin_hypercube(10, 3, 5) != latin_hypercube(10, 3, 6));
}

TEST_CASE("a grid plan expands levels x seeds in order, with the values in every case's TRACK.toml", "[plan]") {
  Dir d;
  const Plan p = d.plan(
      "name = \"g\"\ntrack = \"track.toml\"\nsample = \"sample.toml\"\nseeds = [4, 9]\ncycles = 5\ndesign = \"grid\"\n"
      "[[vary]]\nkey = \"load.stress_max\"\nmin = 200e3\nmax = 400e3\nlevels = 3\n"
      "[[vary]]\nkey = \"load.frequency\"\nmin = 2.0\nmax = 32.0\nlevels = 5\nscale = \"log\"\n"
      "[[vary]]\nkey = \"load.sides\"\nvalues = [\"servo\", \"held\"]\n");
  REQUIRE(p.cases.size() == 3 * 5 * 2 * 2);
  CHECK(p.cases.front().id == "c001");
  CHECK(p.cases.back().id == "c060");
  // Design point major, seed minor; the first parameter varies slowest.
  CHECK(p.cases[0].sample_seed == 4);
  CHECK(p.cases[1].sample_seed == 9);
  CHECK(p.cases[0].point == p.cases[1].point);
  CHECK(num(p.cases[0].values[0]) == Approx(200e3));
  CHECK(num(p.cases.back().values[0]) == Approx(400e3));
  // Log levels are geometric: 2, 4, 8, 16, 32 Hz.
  for (int k = 0; k < 5; ++k) CHECK(num(p.parameters[1].values[static_cast<std::size_t>(k)]) == Approx(2.0 * std::pow(2.0, k)));
  CHECK(std::get<std::string>(p.cases[2].values[2]) == "held");
  // The case's config: base track, the values, its run id, campaign and sample.
  const Case& c = p.cases[3];
  d.write("case.toml", case_track_toml(p, c, "s/sample.toml"));
  const ts::sim::TrackConfig t = ts::sim::load_track_config((d.p / "case.toml").string());
  CHECK(t.run_id == "g.c004");
  CHECK(t.campaign == "g");
  CHECK(t.sample_seed == 9);
  CHECK(t.cycles == 5);
  CHECK(t.stress_max == Approx(num(c.values[0])));
  CHECK(t.frequency == Approx(num(c.values[1])));
  CHECK(t.sides == std::get<std::string>(c.values[2]));
}

TEST_CASE("an LHS plan maps strata onto its ranges; integer ranges stay integers; the default design", "[plan]") {
  Dir d;
  const Plan p = d.plan("name = \"h\"\ntrack = \"track.toml\"\npoints = 8\nseed = 3\n"
                        "[[vary]]\nkey = \"numerics.steps_per_cycle\"\nmin = 1000\nmax = 9000\n"
                        "[[vary]]\nkey = \"load.confinement\"\nmin = 5e3\nmax = 20e3\n");
  REQUIRE(p.cases.size() == 8);  // no `sample`: one case per point, on the track's own sample
  std::set<int> strata;
  for (const Case& c : p.cases) {
    CHECK(c.sample_seed == 0);
    REQUIRE(std::holds_alternative<std::int64_t>(c.values[0]));
    const double v = num(c.values[1]);
    CHECK(v >= 5e3);
    CHECK(v < 20e3);
    strata.insert(static_cast<int>((v - 5e3) / 15e3 * 8));
  }
  CHECK(strata.size() == 8);
  // Without [[vary]]: stress 230-460 kPa, frequency 5-25 Hz, confinement 5-20 kPa; three seeds.
  const Plan q = d.plan("name = \"dflt\"\ntrack = \"track.toml\"\nsample = \"sample.toml\"\n");
  REQUIRE(q.parameters.size() == 3);
  CHECK(q.parameters[0].key == "load.stress_max");
  CHECK(q.parameters[0].min == 230e3);
  CHECK(q.parameters[1].max == 25.0);
  CHECK(q.parameters[2].min == 5e3);
  CHECK(q.seeds == std::vector<std::int64_t>{1, 2, 3});
  CHECK(q.cases.size() == 30);
}

TEST_CASE("plans that cannot be run are refused, naming the key", "[plan]") {
  Dir d;
  const std::string head = "name = \"x\"\ntrack = \"track.toml\"\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"track = \"track.toml\"\n", "name"},
      {"name = \"../x\"\ntrack = \"track.toml\"\n", "name"},
      {"name = \"x\"\ntrack = \"none.toml\"\n", "track"},
      {head + "seeds = [1]\n", "seeds"},
      {head + "sample = \"sample.toml\"\nseeds = []\n", "seeds"},
      {head + "sample = \"sample.toml\"\nseeds = [0]\n", "seeds"},
      {head + "design = \"grid\"\npoints = 4\n", "points"},
      {head + "points = 0\n", "points"},
      {head + "threads = 0\n", "threads"},
      {head + "cycles = -1\n", "cycles"},
      {head + "typo = 1\n", "typo"},
      {head + "[[vary]]\nkey = \"load\"\nvalues = [1]\n", "key"},
      {head + "[[vary]]\nkey = \"load.a.b\"\nvalues = [1]\n", "key"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nvalues = []\n", "values"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nvalues = [1]\nmin = 1\n", "values"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nmin = 9\nmax = 3\n", "max"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nmin = 0\nmax = 3\nscale = \"log\"\n", "min"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nmin = 1\nmax = 3\nscale = \"cubic\"\n", "scale"},
      {head + "design = \"grid\"\n[[vary]]\nkey = \"load.frequency\"\nmin = 1\nmax = 3\nlevels = 1\n", "levels"},
      {head + "cycles = 5\n[[vary]]\nkey = \"load.cycles\"\nvalues = [1, 2]\n", "load.cycles"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nvalues = [1]\n[[vary]]\nkey = \"load.frequency\"\nvalues = [2]\n", "twice"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nmin = 1\nmax = 3\nextra = 2\n", "extra"},
      {head + "[[vary]]\nkey = \"load.frequency\"\nmin = -1.7e308\nmax = 1.7e308\n", "max"},
      {head + "[[vary]]\nkey = \"campaign.x\"\nvalues = [1]\n", "set by the campaign"},
      {head + "[[vary]]\nkey = \"sample.seed\"\nvalues = [1]\n", "set by the campaign"},
      {head + "design = \"grid\"\n[[vary]]\nkey = \"load.a\"\nmin = 1\nmax = 2\nlevels = 1000\n[[vary]]\nkey = \"load.b\"\nmin = 1\n"
              "max = 2\nlevels = 1000\n", "100,000"},
  };
  for (const auto& [text, key] : bad) {
    INFO(text);
    d.write("plan.toml", text);
    try {
      load_plan((d.p / "plan.toml").string());
      FAIL("accepted");
    } catch (const ts::io::InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains(key));
      CHECK_THAT(e.what(), Catch::Contains("plan.toml"));
    }
  }
}
