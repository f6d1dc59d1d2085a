// Scene files: valid input builds the world; bad input is an InputError naming the key path.
#include <unistd.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "common/input.hpp"
#include "dem/run.hpp"
#include "dem/scene.hpp"

using namespace ts;

namespace {

std::string write_scene(const std::string& name, const std::string& text) {
  // One directory per process: ctest runs the test cases as concurrent processes, and two that
  // wrote the same scene name into one directory read each other's half-written files.
  const auto dir = std::filesystem::temp_directory_path() / ("tracksettle_scene_tests_" + std::to_string(::getpid()));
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

TEST_CASE("servo modes read from a scene, a force-driven haversine plate among them", "[dem][scene][servo]") {
  const std::string servo = "\n[[servo]]\nwall = 1\ndirection = [0.0, 1.0]\nmode = \"force_haversine\"\n"
                            "stress_min = 10e3\nstress_max = 420e3\nfrequency = 15.0\nmass = 80.0\n";
  dem::Scene s = dem::load_scene(write_scene("servo.toml", std::string(kValid) + servo));
  REQUIRE(s.world.servos.size() == 1);
  CHECK(s.world.servos[0].mode == dem::Servo::Mode::ForceHaversine);
  CHECK(s.world.servos[0].mass == 80.0);
  CHECK(s.world.servos[0].stress_max == 420e3);
  CHECK_THAT(error_of(std::string(kValid) + replace(servo, "mass = 80.0\n", "")), Catch::Contains("servo[0].mass: required key is missing"));
  CHECK_THAT(error_of(std::string(kValid) + replace(servo, "mass = 80.0", "mass = 0.0")), Catch::Contains("servo[0].mass = 0"));
  CHECK_THAT(error_of(std::string(kValid) + replace(servo, "force_haversine", "hydraulic")),
             Catch::Contains("\"force\" or \"force_haversine\""));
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

TEST_CASE("the solver's domain: read, checked, and a disc outside it refused", "[dem][scene][domain]") {
  auto with = [](const std::string& d) { return replace(kValid, "output_every = 5", "output_every = 5\ndomain = " + d); };
  dem::Scene s = dem::load_scene(write_scene("domain.toml", with("[-1.0, 1.0, -0.5, 2.0]")));
  CHECK(s.world.settings.domain.xlo == -1.0);
  CHECK(s.world.settings.domain.yhi == 2.0);
  CHECK(s.world.settings.domain.bounded());
  CHECK_FALSE(dem::load_scene(write_scene("ok.toml", kValid)).world.settings.domain.bounded());
  CHECK_THAT(error_of(with("[-1.0, 1.0, -0.5]")), Catch::Contains("solver.domain = [ -1.0, 1.0, -0.5 ]: expected [xlo, xhi, ylo, yhi] (m)"));
  CHECK_THAT(error_of(with("[1.0, -1.0, -0.5, 2.0]")), Catch::Contains("with xhi > xlo and yhi > ylo"));
  CHECK_THAT(error_of(with("[-1.0, 1.0, -0.5, inf]")), Catch::Contains("solver.domain = [ -1.0, 1.0, -0.5, inf ]: expected an array of finite numbers"));
  CHECK_THAT(error_of(with("[\"a\", 1.0, -0.5, 2.0]")), Catch::Contains("solver.domain"));
  // Disc 7 is at (0, 0.1): a domain that leaves it out is refused before any step.
  CHECK_THAT(error_of(with("[-1.0, 1.0, 0.2, 2.0]")), Catch::Contains("disc 7 at (0.000000, 0.100000) m: outside the domain"));
}

TEST_CASE("a wall's surface id: read, and out of range refused", "[dem][scene][walls]") {
  dem::Scene s = dem::load_scene(write_scene("surface.toml", replace(kValid, "ks = 3.0e7\nfriction = 0.8", "ks = 3.0e7\nfriction = 0.8\nsurface = 3")));
  REQUIRE(s.world.walls.size() == 1);
  CHECK(s.world.walls[0].surface == 3);
  CHECK_THAT(error_of(replace(kValid, "ks = 3.0e7\nfriction = 0.8", "ks = 3.0e7\nfriction = 0.8\nsurface = -1")),
             Catch::Contains("wall[0].surface = -1: must be an integer in [0, 1000000]"));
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

namespace {

// A bonded chain cantilever as a scene file (numerics.md section 7.4): n + 1 discs of radius
// r at spacing l = 2r, disc 0 fixed, bonds with the seed paper's stiffness, a negligible linear
// contact (1 N/m), local damping for a quasi-static response, and a tip [[load]] with history.
std::string cantilever_scene(int n, double tip_force, const std::string& history, std::int64_t steps,
                             double sigma_c) {
  std::string s = R"(
[solver]
dt = "auto"
steps = )" + std::to_string(steps) + R"(
local_damping = 0.7
output_every = )" + std::to_string(steps) + R"(
vtk_every = -1

[[material]]
name = "m"
density = 2700.0
kn = 1.0
)";
  for (int k = 0; k <= n; ++k) {
    s += "\n[[disc]]\nid = " + std::to_string(k) + "\nx = " + std::to_string(0.02 * k) +
         "\ny = 0.0\nr = 0.01\nmaterial = \"m\"\n" + (k == 0 ? "fixed = true\n" : "");
  }
  for (int k = 0; k < n; ++k) {
    s += "\n[[bond]]\na = " + std::to_string(k) + "\nb = " + std::to_string(k + 1) +
         "\nkn = 6.25e10\ntensile_strength = " + std::to_string(sigma_c) + "\nshear_strength = 1e12\n";
  }
  s += "\n[[load]]\ndisc = " + std::to_string(n) + "\nfy = " + std::to_string(-tip_force) + "\n" + history;
  return s;
}

}  // namespace

TEST_CASE("a scene-file tip load bends a bonded cantilever as the discrete beam formula", "[dem][scene][bonds]") {
  // delta = (P l^2 / (kn I)) (n^3/3 - n/12) + n P / (ks A)  (numerics.md 7.4), R = r/2,
  // A = 2R, I = (2/3) R^3. Settled under local damping: tolerance 2 % (as the in-code test).
  const int n = 10;
  const double r = 0.01, R = 0.5 * r, A = 2 * R, I = 2.0 / 3.0 * R * R * R, l = 2 * r, k = 6.25e10, P = 1.0;
  dem::Scene s = dem::load_scene(write_scene("cantilever.toml", cantilever_scene(n, P, "", 200000, 1e12)));
  REQUIRE(s.world.loads.size() == 1);
  dem::initialize_scene(s);
  s.world.run(s.run.steps);
  const double expected = P * l * l / (k * I) * (n * n * n / 3.0 - n / 12.0) + n * P / (k * A);
  CHECK(-s.world.discs.y[s.world.index_of_tag(n)] == Approx(expected).epsilon(2e-2));
  CHECK(s.world.bond_events.empty());
}

TEST_CASE("a ramped scene-file tip load breaks the cantilever's root bond at the predicted load", "[dem][scene][bonds]") {
  // The root bond (discs 0-1, contact point at x = l/2) carries the moment P (n - 1/2) l and
  // shear P; with sigma = F_n/A + |M| R / I and F_n ~ 0 it breaks in bending at
  // P_break = sigma_c I / (R (n - 1/2) l). The load ramps to 1.5 P_break over 3 s
  // (quasi-static: the chain's first period is ~0.03 s). Tolerance 2 %: the damped response
  // lags the ramp by a fraction of a period.
  const int n = 10;
  const double r = 0.01, R = 0.5 * r, I = 2.0 / 3.0 * R * R * R, l = 2 * r, sigma_c = 1e5;
  const double P_break = sigma_c * I / (R * (n - 0.5) * l);
  const double T = 3.0, P_max = 1.5 * P_break;
  const std::string ramp = "history = { type = \"ramp\", duration = " + std::to_string(T) + " }\n";
  dem::Scene s = dem::load_scene(write_scene("cantilever_break.toml", cantilever_scene(n, P_max, ramp, 1, sigma_c)));
  dem::initialize_scene(s);
  dem::World& w = s.world;
  while (w.bond_events.empty() && w.time() < T) w.step();
  REQUIRE(w.bond_events.size() == 1);
  const dem::BondEvent& e = w.bond_events[0];
  CHECK(std::min(e.disc_a, e.disc_b) == 0);  // the root bond
  CHECK(e.mode == dem::BondBreak::Tension);
  CHECK(e.bending_share > 0.99);
  CHECK(P_max * e.time / T == Approx(P_break).epsilon(2e-2));
}

TEST_CASE("scene-file loads and per-degree-of-freedom velocity drives", "[dem][scene]") {
  // Disc 1: x driven by a ramp history v_x = 0.2 t / 0.01 (midpoint rule: exact displacement
  // 0.2 t^2 / (2 * 0.01)), y free under gravity (exact for leapfrog: y0 - g t^2 / 2).
  // Disc 2: constant force and moment from rest, x = F t^2 / (2m), omega = M t / I.
  std::string text = R"(
[solver]
dt = 1e-5
steps = 1000
gravity = [0.0, -9.81]

[[material]]
name = "m"
density = 2700.0
kn = 1e6

[[disc]]
id = 1
x = 0.0
y = 0.0
r = 0.01
material = "m"

[[disc]]
id = 2
x = 1.0
y = 0.0
r = 0.01
material = "m"

[[velocity]]
disc = 1
vx = 0.2
history = { type = "ramp", duration = 0.01 }

[[load]]
disc = 2
fx = 2.0
fy = 26.4
moment = 0.003
)";
  dem::Scene s = dem::load_scene(write_scene("drives.toml", text));
  dem::initialize_scene(s);
  dem::World& w = s.world;
  w.run(1000);
  const double t = w.time(), g = 9.81;
  const std::size_t a = w.index_of_tag(0), b = w.index_of_tag(1);
  CHECK(w.discs.x[a] == Approx(0.2 * t * t / (2 * 0.01)).epsilon(1e-9));
  CHECK(w.discs.y[a] == Approx(-0.5 * g * t * t).epsilon(1e-9));
  const double m = w.discs.mass[b];
  CHECK(w.discs.x[b] - 1.0 == Approx(2.0 * t * t / (2 * m)).epsilon(1e-9));
  CHECK(w.discs.y[b] == Approx((26.4 / m - g) * t * t / 2).epsilon(1e-9));
  CHECK(w.discs.omega[b] == Approx(0.003 / w.discs.inertia[b] * (t - 0.5 * w.dt())).epsilon(1e-9));
  // The ledger books the drive's reaction work and the loads' work: it closes (no contacts).
  const dem::EnergyLedger e = w.energy();
  CHECK(std::fabs(e.balance()) < 1e-6 * e.scale());
}

TEST_CASE("scene loads and clumps: what is refused, with the reason", "[dem][scene]") {
  const std::string base = std::string(kValid) + R"(
[[disc]]
id = 8
x = 0.0
y = 0.2
r = 0.005
material = "ballast"
)";
  // A clump member's own velocity would be silently overwritten.
  CHECK_THAT(error_of(replace(base, "id = 8\n", "id = 8\nvx = 0.5\n") + "[[clump]]\nid = 1\ndiscs = [7, 8]\n"),
             Catch::Contains("clump[0].discs") && Catch::Contains("sets vx, vy or omega"));
  // A [[bond]] between discs 0.09 m apart.
  CHECK_THAT(error_of(base + "[[bond]]\na = 7\nb = 8\nkn = 1e10\ntensile_strength = 1e6\nshear_strength = 1e6\n"),
             Catch::Contains("bond[0].b") && Catch::Contains("0.09 m apart"));
  // ... accepted when the user says so.
  CHECK(error_of(base + "[[bond]]\na = 7\nb = 8\ngap = 0.1\nkn = 1e10\ntensile_strength = 1e6\nshear_strength = 1e6\n") == "");
  CHECK_THAT(error_of(base + "[[load]]\ndisc = 99\nfx = 1.0\n"), Catch::Contains("load[0].disc") && Catch::Contains("no disc"));
  CHECK_THAT(error_of(base + "[[load]]\nclump = 3\nfx = 1.0\n"), Catch::Contains("load[0].clump"));
  CHECK_THAT(error_of(base + "[[load]]\ndisc = 7\nfx = 1.0\nhistory = { type = \"wave\" }\n"),
             Catch::Contains("load[0].history.type"));
  CHECK_THAT(error_of(base + "[[load]]\ndisc = 7\nfx = 1.0\nhistory = { type = \"pulse\" }\n"),
             Catch::Contains("load[0].history.duration"));
  CHECK_THAT(error_of(base + "[[velocity]]\ndisc = 7\n"), Catch::Contains("velocity[0]") && Catch::Contains("at least one"));
  CHECK_THAT(error_of(base + "[[clump]]\nid = 1\ndiscs = [7, 8]\n[[velocity]]\ndisc = 7\nvx = 1.0\n"),
             Catch::Contains("clump member"));
  CHECK_THAT(error_of(base + "[[load]]\ndisc = 7\nfx = 1.0\nhistory = { type = \"table\", points = [0.0, 1.0, 0.0, 2.0] }\n"),
             Catch::Contains("history.points") && Catch::Contains("increase"));
}

TEST_CASE("contact coefficients are read by the keys their sub-models declare", "[dem][scene][law]") {
  // Defaults and fallbacks as declared: ks takes kn, c_r its default, a wall without its own
  // damping ratios or rolling friction takes the disc's (< 0 on the wall), one with them its own.
  const std::string scene = replace(replace(kValid, "ks = 3.58e8\n", ""), "ks = 3.0e7\nfriction = 0.8\n",
                                    "ks = 3.0e7\nfriction = 0.8\nrolling_friction = 0.1\n");
  dem::Scene s = dem::load_scene(write_scene("coefficients.toml", scene));
  const dem::Material& m = s.world.materials.at(0);
  CHECK(m.ks == m.kn);
  CHECK(m.rolling_stiffness == 2.25);
  CHECK(m.rolling_friction == 0.0);
  const dem::Wall& w = s.world.walls.at(0);
  CHECK(w.normal_damping_ratio < 0.0);
  CHECK(w.shear_damping_ratio < 0.0);
  CHECK(w.rolling_friction == 0.1);
  // Every declared coefficient out of its range is refused with its key and its message.
  dem::ContactLaw::for_each_coefficient([&](const auto& c) {
    const std::string key = c.key;
    CAPTURE(key);
    // The [[material]] block of kValid with `key = -1` (replacing its line where it has one).
    std::string bad = kValid;
    const std::string block_end = "friction = 0.8\n\n[[disc]]";
    if (key == "kn" || key == "ks") {
      bad = replace(bad, key + " = 3.58e8", key + " = -1");
    } else if (key == "friction") {
      bad = replace(bad, block_end, "friction = -1\n\n[[disc]]");
    } else {
      bad = replace(bad, block_end, "friction = 0.8\n" + key + " = -1\n\n[[disc]]");
    }
    CHECK_THAT(error_of(bad),
               Catch::Contains("material[0]." + key + " = -1: " + c.range_message));
  });
}
