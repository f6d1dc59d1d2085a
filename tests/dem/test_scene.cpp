// Scene files: valid input builds the world; bad input is an InputError naming the key path.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "common/input.hpp"
#include "dem/run.hpp"
#include "dem/scene.hpp"

using namespace ts;

namespace {

std::string write_scene(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "tracksettle_scene_tests";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

const char* kValid = R"(
[solver]
dt = 1e-5
steps = 10
gravity = [0.0, -9.81]
stiffness_mode = "ball"
output_every = 5

[[material]]
name = "ballast"
density = 2700.0
kn = 3.58e8
ks = 3.58e8
friction = 0.8

[[disc]]
id = 7
x = 0.0
y = 0.1
r = 0.005
material = "ballast"

[[wall]]
id = 1
x1 = -1.0
y1 = 0.0
x2 = 1.0
y2 = 0.0
kn = 3.0e7
ks = 3.0e7
friction = 0.8
)";

std::string error_of(const std::string& text) {
  const std::string path = write_scene("bad.toml", text);
  try {
    dem::Scene s = dem::load_scene(path);
    dem::initialize_scene(s);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST_CASE("a valid scene loads", "[dem][scene]") {
  dem::Scene s = dem::load_scene(write_scene("ok.toml", kValid));
  CHECK(s.world.discs.size() == 1);
  CHECK(s.world.discs.id[0] == 7);
  CHECK(s.world.walls.size() == 1);
  CHECK(s.world.settings.stiffness_mode == dem::StiffnessMode::Ball);
  CHECK(s.run.steps == 10);
  CHECK(s.world.discs.mass[0] == Approx(2700 * M_PI * 0.005 * 0.005));
}

TEST_CASE("bad scenes name the key path", "[dem][scene]") {
  CHECK_THAT(error_of(replace(kValid, "r = 0.005", "r = -0.003")),
             Catch::Contains("disc[0].r = -0.003: radius must be > 0"));
  CHECK_THAT(error_of(replace(kValid, "steps = 10", "stepz = 10")),
             Catch::Contains("solver.steps: required key is missing"));
  CHECK_THAT(error_of(replace(kValid, "output_every = 5", "output_every = 5\nfoo = 1")),
             Catch::Contains("solver.foo: unknown key"));
  CHECK_THAT(error_of(replace(kValid, "material = \"ballast\"", "material = \"granite\"")),
             Catch::Contains("disc[0].material = \"granite\": no [[material]] has this name"));
  CHECK_THAT(error_of(replace(kValid, "dt = 1e-5", "dt = \"fast\"")),
             Catch::Contains("solver.dt = \"fast\": expected a number or \"auto\""));
  CHECK_THAT(error_of(replace(kValid, "kn = 3.0e7", "kn = \"stiff\"")),
             Catch::Contains("wall[0].kn = \"stiff\": expected a number"));
  CHECK_THAT(error_of(replace(kValid, "x1 = -1.0", "x1 = 1.0")),
             Catch::Contains("wall[0].x2"));
  CHECK_THAT(error_of(replace(kValid, "[[disc]]\nid = 7", "[[disc]]\nid = 7\nid2 = 3")),
             Catch::Contains("disc[0].id2: unknown key"));
  CHECK_THAT(error_of("[solver\nsteps=1"), Catch::Contains("bad.toml:"));
  CHECK_THAT(error_of(replace(kValid, "gravity = [0.0, -9.81]",
                              "gravity = [0.0, -9.81]\nperiodic_x = [0.0, 0.01]")),
             Catch::Contains("periodic cell in x is too small"));
  CHECK_THAT(error_of(replace(kValid, "friction = 0.8\n\n[[disc]]", "friction = -1\n\n[[disc]]")),
             Catch::Contains("material[0].friction = -1: must be >= 0"));
}

TEST_CASE("lattice generator matches LAMMPS hex lattice", "[dem][scene]") {
  // lattice hex a, region 0..nx x 0..ny unit cells: 2 nx ny discs, cell a x sqrt(3) a.
  const std::string text = R"(
[solver]
dt = 2e-6
steps = 0
periodic_x = [0.0, 0.0796]
periodic_y = [0.0, 0.068930]
[[material]]
name = "b"
density = 2700.0
kn = 1.79e8
[[lattice]]
spacing = 0.00995
nx = 8
ny = 4
r = 0.005
material = "b"
velocity_noise = 0.001
)";
  dem::Scene s = dem::load_scene(write_scene("lattice.toml", text));
  REQUIRE(s.world.discs.size() == 64);
  dem::initialize_scene(s);
  // Spacing 9.95 mm < 10 mm diameter: every disc touches its 6 neighbours, 3 per disc in the
  // half list.
  CHECK(s.world.active_contacts() == 3 * 64);
}

TEST_CASE("bond scene keys and the two readings of the bond stiffness", "[dem][scene][bonds]") {
  const std::string text = R"(
[solver]
steps = 0
[[material]]
name = "b"
density = 2700.0
kn = 1e6
[[disc]]
id = 1
x = 0.0
y = 0.0
r = 0.01
material = "b"
[[disc]]
id = 2
x = 0.02
y = 0.0
r = 0.01
material = "b"
[[disc]]
id = 3
x = 0.04
y = 0.0
r = 0.01
material = "b"
[[bond]]
a = 1
b = 2
kn = 6.25e10
tensile_strength = 5.78e6
shear_strength = 5.78e6
[[bond_group]]
discs = [2, 3]
kn = 6.25e10
tensile_strength = 5.78e6
shear_strength = 5.78e6
stiffness_unit = "N/m"
)";
  dem::Scene s = dem::load_scene(write_scene("bonds.toml", text));
  REQUIRE(s.world.bonds.size() == 2);
  dem::initialize_scene(s);
  // R = 0.5 r = 5 mm, A = 2 R = 0.01 m^2 per metre: N/m^3 kept, N/m divided by A.
  CHECK(s.world.bonds.kn[0] == Approx(6.25e10));
  CHECK(s.world.bonds.kn[1] == Approx(6.25e10 / 0.01));
  CHECK_THAT(error_of(replace(text, "a = 1\nb = 2", "a = 1\nb = 9")),
             Catch::Contains("bond[0].b = 9: no disc has this id"));
  CHECK_THAT(error_of(replace(text, "stiffness_unit = \"N/m\"", "stiffness_unit = \"psi\"")),
             Catch::Contains("bond_group[0].stiffness_unit"));
}
