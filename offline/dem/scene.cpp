#include "dem/scene.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <set>

#include "common/input.hpp"
#include "common/time_function.hpp"

namespace ts::dem {
namespace {

using io::InputError;
using io::Table;

bool toml_is_string(const Table& t, std::string_view key);

void read_solver(const Table& t, Scene& s) {
  SolverSettings& st = s.world.settings;
  auto dt = t.number_or_word("dt", "auto", 0.0);
  st.dt = dt ? *dt : 0.0;
  if (dt && *dt < 0.0) t.fail("dt", "must be > 0 or \"auto\"");
  if (dt && *dt == 0.0 && t.has("dt")) t.fail("dt", "must be > 0 or \"auto\"");
  s.run.steps = t.integer("steps");
  if (s.run.steps < 0) t.fail("steps", "must be >= 0");
  auto g = t.vec2_or("gravity", {0.0, 0.0});
  st.gravity = {g[0], g[1]};
  st.local_damping = t.number_or("local_damping", 0.0);
  if (st.local_damping < 0.0 || st.local_damping >= 1.0) {
    t.fail("local_damping", "must be in [0, 1)");
  }
  st.stiffness_mode = read_stiffness_mode(t, "contact");
  s.run.output_every = t.integer_or("output_every", 1000);
  if (s.run.output_every <= 0) t.fail("output_every", "must be > 0");
  s.run.vtk_every = t.integer_or("vtk_every", 0);
  for (const char* axis : {"periodic_x", "periodic_y"}) {
    if (!t.has(axis)) {
      t.number_or(axis, 0.0);  // mark as known
      continue;
    }
    auto p = t.vec2(axis);
    if (!(p[1] > p[0])) t.fail(axis, "expected [lo, hi] with hi > lo");
    if (axis[9] == 'x') {
      s.world.cell.px = true;
      s.world.cell.xlo = p[0];
      s.world.cell.xhi = p[1];
    } else {
      s.world.cell.py = true;
      s.world.cell.ylo = p[0];
      s.world.cell.yhi = p[1];
    }
  }
  st.skin = t.number_or("skin", 0.0);
  if (st.skin < 0.0) t.fail("skin", "must be >= 0 (0 = automatic)");
  st.adaptive_skin = t.number_or("adaptive_skin", 0.0);
  if (!(st.adaptive_skin >= 0.0 && st.adaptive_skin <= 1000.0)) t.fail("adaptive_skin", "must be in [0, 1000] skins (0 = off)");
  if (t.has("domain")) {
    // Where free discs may be: one leaving it is retired (dem::Domain).
    const std::vector<double> d = t.numbers("domain");
    if (d.size() != 4) t.fail("domain", "expected [xlo, xhi, ylo, yhi] (m)");
    if (!(d[1] > d[0] && d[3] > d[2])) t.fail("domain", "expected [xlo, xhi, ylo, yhi] with xhi > xlo and yhi > ylo");
    st.domain = {d[0], d[1], d[2], d[3]};
  }
  st.dt_safety = t.number_or("dt_safety", 0.8);
  if (!(st.dt_safety > 0.0 && st.dt_safety <= 1.0)) t.fail("dt_safety", "must be in (0, 1]");
  st.mass_scaling = t.boolean_or("mass_scaling", false);
  st.mass_scaling_dt = t.number_or("mass_scaling_dt", 0.0);
  if (st.mass_scaling && !(st.mass_scaling_dt > 0.0)) {
    t.fail("mass_scaling_dt", "must be > 0 when mass_scaling = true (target time step, s)");
  }
  st.track_energy = t.boolean_or("track_energy", true);
  st.max_overlap_ratio = t.number_or("max_overlap_ratio", 0.5);
  if (!(st.max_overlap_ratio > 0.0)) t.fail("max_overlap_ratio", "must be > 0");
  st.threads = static_cast<int>(t.integer_or("threads", 0));
  if (st.threads < 0) t.fail("threads", "must be >= 0 (0 = OMP_NUM_THREADS)");
  st.reorder_every = static_cast<int>(t.integer_or("reorder_every", 16));
  if (st.reorder_every < 0) t.fail("reorder_every", "must be >= 0");
  t.finish();
}

// One contact coefficient as its sub-model declares it: required, or defaulting to another
// key's value (read before it) or to a number; checked against its range. `field` = nullptr:
// this body has no such field (walls take the disc's).
template <class C>
void read_coefficient(const Table& t, const C& c, double* field, bool optional,
                      std::vector<std::pair<std::string_view, double>>& read) {
  if (field == nullptr || (optional && !t.has(c.key))) return;
  double fallback = c.fallback;
  if (c.fallback_key != nullptr) {
    for (const auto& [key, value] : read) {
      if (key == c.fallback_key) fallback = value;
    }
  }
  const double v = c.required ? t.number(c.key) : t.number_or(c.key, fallback);
  if (!in_range(c.range, v)) t.fail(c.key, c.range_message);
  *field = v;
  read.emplace_back(c.key, v);
}

Material read_material(const Table& t) {
  Material m;
  m.name = t.string("name");
  m.density = t.number("density");
  if (!(m.density > 0.0)) t.fail("density", "must be > 0 (kg/m^3)");
  read_contact_coefficients(t, m);
  t.finish();
  return m;
}

std::int32_t material_index(const Table& t, const std::map<std::string, std::int32_t>& names) {
  const std::string name = t.string("material");
  auto it = names.find(name);
  if (it == names.end()) t.fail("material", "no [[material]] has this name");
  return it->second;
}

// Disc ids to creation tags, for bonds and groups.
using IdMap = std::map<std::int64_t, std::int32_t>;

// mass <= 0: density * pi r^2 of the disc's material.
void add_disc(World& w, std::set<std::int64_t>& ids, const Table& t, std::int64_t id, double x,
              double y, double r, std::int32_t mat, bool fixed, double vx, double vy,
              double omega, const char* id_key, double mass = 0.0) {
  if (!ids.insert(id).second) t.fail(id_key, "duplicate disc id");
  if (mass <= 0.0) mass = w.materials[static_cast<std::size_t>(mat)].density * M_PI * r * r;
  const std::size_t i = w.discs.add(id, x, y, r, mass, mat, fixed);
  w.discs.vx[i] = vx;
  w.discs.vy[i] = vy;
  w.discs.omega[i] = omega;
}

void read_disc(const Table& t, World& w, std::set<std::int64_t>& ids,
               const std::map<std::string, std::int32_t>& names, std::set<std::int32_t>& moving) {
  if (t.has("vx") || t.has("vy") || t.has("omega")) moving.insert(static_cast<std::int32_t>(w.discs.size()));
  const std::int64_t id = t.integer("id");
  const double x = t.number("x"), y = t.number("y"), r = t.number("r");
  if (!(r > 0.0)) t.fail("r", "radius must be > 0");
  const std::int32_t mat = material_index(t, names);
  // Optional mass (kg per metre of thickness) instead of density * pi r^2: the sample
  // generator gives a grain's discs the mass of the outline they represent.
  const std::optional<double> mass = t.optional_number("mass");
  if (mass && !(*mass > 0.0)) t.fail("mass", "must be > 0 (kg/m)");
  add_disc(w, ids, t, id, x, y, r, mat, t.boolean_or("fixed", false), t.number_or("vx", 0.0),
           t.number_or("vy", 0.0), t.number_or("omega", 0.0), "id", mass.value_or(0.0));
  w.discs.grain.back() = t.integer_or("grain", -1);
  t.finish();
}

// [[lattice]]: a hexagonal lattice as LAMMPS builds it (`lattice hex a`): a unit cell of
// a x sqrt(3) a with basis (0, 0) and (1/2, 1/2), repeated nx x ny times from `origin`.
// Optional: velocity_noise (uniform in [-v, v] per component), radius_spread s (radius uniform
// in [r (1 - s), r]), seed.
void read_lattice(const Table& t, World& w, std::set<std::int64_t>& ids,
                  const std::map<std::string, std::int32_t>& names) {
  const std::string type = t.string_or("type", "hex");
  if (type != "hex") t.fail("type", "only \"hex\" is supported");
  const double a = t.number("spacing");
  if (!(a > 0.0)) t.fail("spacing", "must be > 0 (m)");
  const std::int64_t nx = t.integer("nx"), ny = t.integer("ny");
  if (nx <= 0) t.fail("nx", "must be > 0");
  if (ny <= 0) t.fail("ny", "must be > 0");
  if (nx * ny > 50'000'000) t.fail("nx", "lattice too large (nx * ny > 5e7)");
  const double r = t.number("r");
  if (!(r > 0.0)) t.fail("r", "radius must be > 0");
  const auto origin = t.vec2_or("origin", {0.0, 0.0});
  const std::int32_t mat = material_index(t, names);
  const double noise = t.number_or("velocity_noise", 0.0);
  if (noise < 0.0) t.fail("velocity_noise", "must be >= 0 (m/s)");
  const double spread = t.number_or("radius_spread", 0.0);
  if (spread < 0.0 || spread >= 1.0) t.fail("radius_spread", "must be in [0, 1)");
  const std::int64_t seed = t.integer_or("seed", 1);
  std::int64_t next_id = t.integer_or("id_start", ids.empty() ? 1 : *ids.rbegin() + 1);
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  std::uniform_real_distribution<double> u(-noise, noise), unit(0.0, 1.0);
  const double h = std::sqrt(3.0) * a;
  for (std::int64_t iy = 0; iy < ny; ++iy) {
    for (std::int64_t ix = 0; ix < nx; ++ix) {
      for (int b = 0; b < 2; ++b) {
        const double x = origin[0] + (static_cast<double>(ix) + 0.5 * b) * a;
        const double y = origin[1] + (static_cast<double>(iy) + 0.5 * b) * h;
        const double vx = noise > 0.0 ? u(rng) : 0.0;
        const double vy = noise > 0.0 ? u(rng) : 0.0;
        const double ri = spread > 0.0 ? r * (1.0 - spread * unit(rng)) : r;
        add_disc(w, ids, t, next_id++, x, y, ri, mat, false, vx, vy, 0.0, "id_start");
      }
    }
  }
  t.finish();
}

struct BondParams {
  double kn, ks, sigma_c, tau_c, lambda, phi;
  std::int64_t grain;
  bool per_bond;  // stiffness given in N/m (per bond) rather than N/m^3
};

BondParams read_bond_params(const Table& t) {
  BondParams p;
  p.kn = t.number("kn");
  if (!(p.kn > 0.0)) t.fail("kn", "must be > 0 (N/m^3: bond stress per displacement)");
  p.ks = t.number_or("ks", p.kn);
  if (p.ks < 0.0) t.fail("ks", "must be >= 0 (N/m^3)");
  p.sigma_c = t.number("tensile_strength");
  if (!(p.sigma_c > 0.0)) t.fail("tensile_strength", "must be > 0 (Pa)");
  p.tau_c = t.number("shear_strength");
  if (!(p.tau_c > 0.0)) t.fail("shear_strength", "must be > 0 (Pa)");
  p.lambda = t.number_or("radius_multiplier", 0.5);
  if (!(p.lambda > 0.0 && p.lambda <= 1.0)) t.fail("radius_multiplier", "must be in (0, 1]");
  p.phi = t.number_or("friction_deg", 0.0);
  if (p.phi < 0.0 || p.phi >= 90.0) t.fail("friction_deg", "must be in [0, 90) degrees");
  p.grain = t.integer_or("grain", -1);
  p.per_bond = read_bond_stiffness_per_bond(t);
  return p;
}

// Adds a bond between two discs (tags equal indices before initialization), converting a
// per-bond stiffness (N/m) to stress per displacement (N/m^3) with the bond's area.
void add_bond(World& w, std::int32_t a, std::int32_t b, const BondParams& p) {
  const double area = p.per_bond ? bond_area(p.lambda, w.discs.radius[static_cast<std::size_t>(a)],
                                             w.discs.radius[static_cast<std::size_t>(b)])
                                 : 1.0;
  w.bonds.add(a, b, p.kn / area, p.ks / area, p.sigma_c, p.tau_c, p.lambda, p.grain, p.phi);
}

std::int32_t disc_tag(const Table& t, const char* key, const IdMap& ids) {
  const std::int64_t id = t.integer(key);
  auto it = ids.find(id);
  if (it == ids.end()) t.fail(key, "no disc has this id");
  return it->second;
}

// [[bond]]: the two discs must touch (gap d - (rA + rB) at most `gap`, default 1e-9 m as for
// [[bond_group]]): a bond between distant discs would pull them together with the full bond
// stiffness from the first step.
void read_bond(const Table& t, World& w, const IdMap& ids) {
  const std::int32_t a = disc_tag(t, "a", ids), b = disc_tag(t, "b", ids);
  if (a == b) t.fail("b", "a bond needs two different discs");
  const double gap = t.number_or("gap", 1e-9);
  if (!(gap >= 0.0)) t.fail("gap", "must be >= 0 (m)");
  const BondParams p = read_bond_params(t);
  t.finish();
  const Discs& d = w.discs;  // tags equal indices before initialization
  const std::size_t ia = static_cast<std::size_t>(a), ib = static_cast<std::size_t>(b);
  double dx = d.x[ib] - d.x[ia], dy = d.y[ib] - d.y[ia];
  w.cell.shorten(dx, dy);
  const double g = std::sqrt(dx * dx + dy * dy) - d.radius[ia] - d.radius[ib];
  if (g > gap) {
    t.fail("b", "discs " + std::to_string(d.id[ia]) + " and " + std::to_string(d.id[ib]) + " are " + io::format_number(g) +
                    " m apart (gap limit " + io::format_number(gap) + " m): a bond joins touching discs; raise `gap` if meant");
  }
  add_bond(w, a, b, p);
}

// [[bond_group]]: bonds every pair of the listed discs (or "all") whose gap
// d - (rA + rB) is at most `gap` (m). A sweep along x keeps it O(N log N) for large groups.
void read_bond_group(const Table& t, World& w, const IdMap& ids) {
  std::vector<std::int32_t> members;
  if (t.has("discs") && toml_is_string(t, "discs")) {
    if (t.string("discs") != "all") t.fail("discs", "expected an array of disc ids or \"all\"");
    for (const auto& [id, tag] : ids) members.push_back(tag);
  } else {
    for (std::int64_t id : t.integers("discs")) {
      auto it = ids.find(id);
      if (it == ids.end()) t.fail("discs", "disc id " + std::to_string(id) + " does not exist");
      members.push_back(it->second);
    }
  }
  const double gap = t.number_or("gap", 1e-9);
  if (gap < 0.0) t.fail("gap", "must be >= 0 (m)");
  const BondParams p = read_bond_params(t);
  t.finish();
  const Discs& d = w.discs;  // tags equal indices before initialization
  double rmax = 0.0;
  for (std::int32_t m : members) rmax = std::max(rmax, d.radius[static_cast<std::size_t>(m)]);
  std::sort(members.begin(), members.end(), [&](std::int32_t a, std::int32_t b) {
    return d.x[static_cast<std::size_t>(a)] < d.x[static_cast<std::size_t>(b)];
  });
  const PeriodicCell& cell = w.cell;
  std::vector<std::pair<std::int32_t, std::int32_t>> found;
  auto test = [&](std::size_t i, std::size_t j) {
    double dx = d.x[j] - d.x[i], dy = d.y[j] - d.y[i];
    cell.shorten(dx, dy);
    if (std::sqrt(dx * dx + dy * dy) - d.radius[i] - d.radius[j] <= gap) {
      found.emplace_back(std::min(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j)),
                         std::max(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j)));
    }
  };
  const double reach = 2.0 * rmax + gap;
  for (std::size_t u = 0; u < members.size(); ++u) {
    const std::size_t i = static_cast<std::size_t>(members[u]);
    for (std::size_t v = u + 1; v < members.size(); ++v) {
      const std::size_t j = static_cast<std::size_t>(members[v]);
      if (d.x[j] - d.x[i] > reach) break;
      test(i, j);
    }
    if (cell.px) {  // partners across the x faces of a periodic cell
      for (std::size_t v = members.size(); v-- > u + 1;) {
        const std::size_t j = static_cast<std::size_t>(members[v]);
        if (d.x[i] + cell.lx() - d.x[j] > reach) break;
        if (d.x[j] - d.x[i] > reach) test(i, j);
      }
    }
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  for (auto [a, b] : found) add_bond(w, a, b, p);
  if (p.grain >= 0) {
    for (std::int32_t m : members) w.discs.grain[static_cast<std::size_t>(m)] = p.grain;
  }
}

// [[clump]]: discs = [ids] move as one rigid body; optional initial vx, vy, omega.
void read_clump(const Table& t, World& w, const IdMap& ids, std::set<std::int64_t>& clump_ids,
                std::set<std::int32_t>& used, const std::set<std::int32_t>& moving) {
  const std::int64_t id = t.integer("id");
  if (!clump_ids.insert(id).second) t.fail("id", "duplicate clump id");
  std::vector<std::int32_t> tags;
  for (std::int64_t disc : t.integers("discs")) {
    auto it = ids.find(disc);
    if (it == ids.end()) t.fail("discs", "disc id " + std::to_string(disc) + " does not exist");
    if (!used.insert(it->second).second) {
      t.fail("discs", "disc id " + std::to_string(disc) + " is already in a clump");
    }
    if (w.discs.fixed[static_cast<std::size_t>(it->second)]) {
      t.fail("discs", "disc id " + std::to_string(disc) + " is fixed; clump members must be free");
    }
    if (moving.count(it->second)) {
      t.fail("discs", "disc id " + std::to_string(disc) +
                          " sets vx, vy or omega; a clump member moves with its clump: give vx, vy, omega on the [[clump]]");
    }
    tags.push_back(it->second);
  }
  if (tags.empty()) t.fail("discs", "a clump needs at least one disc");
  w.clumps.add(id, tags);
  w.clumps.vx.back() = t.number_or("vx", 0.0);
  w.clumps.vy.back() = t.number_or("vy", 0.0);
  w.clumps.omega.back() = t.number_or("omega", 0.0);
  t.finish();
}

void read_wall(const Table& t, World& w, std::set<std::int64_t>& ids) {
  Wall wall;
  wall.id = t.integer("id");
  if (!ids.insert(wall.id).second) t.fail("id", "duplicate wall id");
  wall.p1 = {t.number("x1"), t.number("y1")};
  wall.p2 = {t.number("x2"), t.number("y2")};
  if (norm(wall.p2 - wall.p1) <= 0.0) t.fail("x2", "wall end points must differ");
  read_contact_coefficients(t, wall);
  const Vec2 v{t.number_or("vx", 0.0), t.number_or("vy", 0.0)};
  auto v1 = t.vec2_or("v1", {v.x, v.y});
  auto v2 = t.vec2_or("v2", {v.x, v.y});
  wall.v1 = {v1[0], v1[1]};
  wall.v2 = {v2[0], v2[1]};
  // Segments of one smooth surface (a polyline): one contact per disc, with the closest (Wall::surface).
  const std::int64_t surface = t.integer_or("surface", 0);
  if (surface < 0 || surface > 1000000) t.fail("surface", "must be an integer in [0, 1000000] (0: a wall on its own)");
  wall.surface = static_cast<std::int32_t>(surface);
  t.finish();
  w.walls.push_back(wall);
}

bool toml_is_string(const Table& t, std::string_view key) {
  try {
    (void)t.string(key);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// [[servo]]: a controller on a wall (servo.hpp).
void read_servo(const Table& t, World& w, const std::map<std::int64_t, std::size_t>& walls) {
  auto wall_index = [&](std::int64_t id, const char* key) {
    auto it = walls.find(id);
    if (it == walls.end()) t.fail(key, "no wall has this id");
    return it->second;
  };
  Servo s;
  s.wall_id = w.walls[wall_index(t.integer("wall"), "wall")].id;
  const std::string mode = t.string_or("mode", "stress");
  auto dir = t.vec2("direction");
  const double len = std::hypot(dir[0], dir[1]);
  if (!(len > 0.0)) t.fail("direction", "must be a non-zero vector (into the sample)");
  s.direction = {dir[0] / len, dir[1] / len};
  s.gain = t.number_or("gain", 0.5);
  if (!(s.gain > 0.0 && s.gain <= 1.0)) t.fail("gain", "must be in (0, 1]");
  s.max_speed = t.number_or("max_speed", 1.0);
  if (!(s.max_speed > 0.0)) t.fail("max_speed", "must be > 0 (m/s)");
  if (mode == "stress") {
    s.mode = Servo::Mode::Stress;
    s.stress = t.number("stress");
  } else if (mode == "haversine" || mode == "force_haversine") {
    s.mode = mode == "haversine" ? Servo::Mode::Haversine : Servo::Mode::ForceHaversine;
    if (s.mode == Servo::Mode::ForceHaversine) {
      s.mass = t.number("mass");
      if (!(s.mass > 0.0)) t.fail("mass", "must be > 0 (kg per metre of thickness)");
    }
    s.stress_min = t.number_or("stress_min", 0.0);
    s.stress_max = t.number_or("stress_max", 420e3);
    s.frequency = t.number_or("frequency", 15.0);
    if (!(s.frequency > 0.0)) t.fail("frequency", "must be > 0 (Hz)");
    s.cycles = t.number_or("cycles", 0.0);
    if (!(s.cycles >= 0.0)) t.fail("cycles", "must be >= 0 (0 = forever)");
    if (s.stress_max < s.stress_min) t.fail("stress_max", "must be >= stress_min");
  } else if (mode == "force") {
    s.mode = Servo::Mode::Force;
    s.mass = t.number("mass");
    if (!(s.mass > 0.0)) t.fail("mass", "must be > 0 (kg per metre of thickness)");
    std::vector<double> flat = t.numbers("force_history");
    if (flat.size() < 2 || flat.size() % 2 != 0) {
      t.fail("force_history", "expected a flat list [t0, F0, t1, F1, ...] (s, N/m)");
    }
    for (std::size_t k = 0; k < flat.size(); k += 2) {
      if (k > 0 && !(flat[k] > flat[k - 2])) t.fail("force_history", "times must increase");
      s.history_t.push_back(flat[k]);
      s.history_f.push_back(flat[k + 1]);
    }
  } else {
    t.fail("mode", "must be \"stress\", \"haversine\", \"force\" or \"force_haversine\"");
  }
  if (t.has("span")) {
    auto span = t.integers("span");
    if (span.size() != 2) t.fail("span", "expected two wall ids [a, b]");
    s.span_a_id = w.walls[wall_index(span[0], "span")].id;
    s.span_b_id = w.walls[wall_index(span[1], "span")].id;
  }
  t.finish();
  w.servos.push_back(s);
}

MeasureRegion read_measure(const Table& t) {
  MeasureRegion m;
  m.name = t.string("name");
  m.xmin = t.number("x0");
  m.xmax = t.number("x1");
  m.ymin = t.number("y0");
  m.ymax = t.number("y1");
  if (!(m.xmax > m.xmin)) t.fail("x1", "must be > x0");
  if (!(m.ymax > m.ymin)) t.fail("y1", "must be > y0");
  t.finish();
  return m;
}

// The body a [[load]] or [[velocity]] acts on: `disc = ID` or (loads) `clump = ID`.
struct Target {
  std::int32_t disc_tag = -1, clump = -1;
};

Target read_target(const Table& t, const World& w, const IdMap& ids, bool clumps_allowed) {
  Target g;
  if (t.has("disc") == t.has("clump")) t.fail("disc", clumps_allowed ? "give one of disc = ID or clump = ID" : "give disc = ID");
  if (t.has("disc")) {
    g.disc_tag = disc_tag(t, "disc", ids);
    return g;
  }
  if (!clumps_allowed) t.fail("clump", "a velocity drive acts on a disc (give disc = ID); clumps are not driven");
  const std::int64_t id = t.integer("clump");
  for (std::size_t c = 0; c < w.clumps.size(); ++c) {
    if (w.clumps.id[c] == id) g.clump = static_cast<std::int32_t>(c);
  }
  if (g.clump < 0) t.fail("clump", "no [[clump]] has this id");
  return g;
}

io::TimeFunction read_history(const Table& t) {
  auto h = t.table("history");
  if (!h) return io::TimeFunction::constant();
  io::TimeFunction f = io::read_time_function(*h);
  h->finish();
  return f;
}

// [[load]]: external force (N/m) and moment (N m/m) on a disc or a clump, times history f(t).
void read_load(const Table& t, World& w, const IdMap& ids) {
  const Target g = read_target(t, w, ids, true);
  BodyLoad l;
  l.disc_tag = g.disc_tag;
  l.clump = g.clump;
  l.fx = t.number_or("fx", 0.0);
  l.fy = t.number_or("fy", 0.0);
  l.moment = t.number_or("moment", 0.0);
  for (const char* k : {"fx", "fy", "moment"}) {
    if (!std::isfinite(t.number_or(k, 0.0))) t.fail(k, "must be finite");
  }
  l.history = read_history(t);
  t.finish();
  w.loads.push_back(l);
}

// [[velocity]]: prescribed velocity of the given degrees of freedom (vx, vy, omega: those
// present are driven, the others stay free), times history f(t).
void read_velocity(const Table& t, World& w, const IdMap& ids) {
  const Target g = read_target(t, w, ids, false);
  VelocityDrive d;
  d.disc_tag = g.disc_tag;
  if (t.has("vx")) d.dofs |= VelocityDrive::X, d.vx = t.number("vx");
  if (t.has("vy")) d.dofs |= VelocityDrive::Y, d.vy = t.number("vy");
  if (t.has("omega")) d.dofs |= VelocityDrive::Rotation, d.omega = t.number("omega");
  if (d.dofs == 0) t.fail("vx", "give at least one of vx, vy, omega (the driven degrees of freedom)");
  for (const char* k : {"vx", "vy", "omega"}) {
    if (!std::isfinite(t.number_or(k, 0.0))) t.fail(k, "must be finite");
  }
  d.history = read_history(t);
  t.finish();
  w.drives.push_back(d);
}

// [[monitor]]: name, discs / walls / clumps = [ids], every = N steps (default output_every).
Monitor read_monitor(const Table& t, const World& w, const IdMap& ids, std::int64_t output_every) {
  Monitor m;
  m.name = t.string("name");
  if (m.name.empty() || m.name.find_first_of(",\n\"") != std::string::npos)
    t.fail("name", "must be a non-empty name without commas, quotes or newlines (a CSV field)");
  m.every = t.integer_or("every", output_every);
  if (m.every <= 0) t.fail("every", "must be > 0 (steps)");
  if (t.has("discs")) {
    for (std::int64_t id : t.integers("discs")) {
      auto it = ids.find(id);
      if (it == ids.end()) t.fail("discs", "disc id " + std::to_string(id) + " does not exist");
      m.disc_tags.push_back(it->second);
    }
  }
  if (t.has("walls")) {
    for (std::int64_t id : t.integers("walls")) {
      std::size_t k = 0;
      while (k < w.walls.size() && w.walls[k].id != id) ++k;
      if (k == w.walls.size()) t.fail("walls", "wall id " + std::to_string(id) + " does not exist");
      m.walls.push_back(k);
    }
  }
  if (t.has("clumps")) {
    for (std::int64_t id : t.integers("clumps")) {
      std::size_t k = 0;
      while (k < w.clumps.size() && w.clumps.id[k] != id) ++k;
      if (k == w.clumps.size()) t.fail("clumps", "clump id " + std::to_string(id) + " does not exist");
      m.clumps.push_back(k);
    }
  }
  if (m.disc_tags.empty() && m.walls.empty() && m.clumps.empty()) t.fail("discs", "a monitor needs discs, walls or clumps");
  t.finish();
  return m;
}

}  // namespace

StiffnessMode read_stiffness_mode(const io::Table& t, std::string_view fallback) {
  const std::string mode = t.string_or("stiffness_mode", fallback);
  if (mode == "contact") return StiffnessMode::Contact;
  if (mode == "ball") return StiffnessMode::Ball;
  t.fail("stiffness_mode", "must be \"contact\" or \"ball\"");
}

void read_contact_coefficients(const io::Table& t, Material& m) {
  std::vector<std::pair<std::string_view, double>> read;
  ContactLaw::for_each_coefficient([&](const auto& c) { read_coefficient(t, c, &(m.*c.material), false, read); });
}

void read_contact_coefficients(const io::Table& t, Wall& w) {
  std::vector<std::pair<std::string_view, double>> read;
  ContactLaw::for_each_coefficient([&](const auto& c) {
    read_coefficient(t, c, c.wall ? &(w.*c.wall) : nullptr, c.wall_mix == WallMix::OwnOrDisc, read);
  });
}

bool read_bond_stiffness_per_bond(const io::Table& t) {
  const std::string unit = t.string_or("stiffness_unit", "N/m^3");
  if (unit != "N/m^3" && unit != "N/m") {
    t.fail("stiffness_unit", "must be \"N/m^3\" (stress per displacement, PFC) or \"N/m\" (per bond)");
  }
  return unit == "N/m";
}

Scene load_scene(const std::string& file) {
  const toml::table root_table = io::parse_toml_file(file);
  Table root(root_table, "", file);
  Scene s;
  s.file = file;
  World& w = s.world;

  auto solver = root.table("solver");
  if (!solver) throw InputError(file + ": solver: required table [solver] is missing");
  read_solver(*solver, s);

  std::map<std::string, std::int32_t> names;
  for (const Table& t : root.tables("material")) {
    Material m = read_material(t);
    if (names.count(m.name)) t.fail("name", "duplicate material name");
    names[m.name] = static_cast<std::int32_t>(w.materials.size());
    w.materials.push_back(m);
  }
  if (w.materials.empty()) throw InputError(file + ": material: at least one [[material]] is required");

  std::set<std::int64_t> disc_ids, wall_ids;
  std::set<std::int32_t> moving;  // discs given their own vx, vy or omega
  for (const Table& t : root.tables("disc")) read_disc(t, w, disc_ids, names, moving);
  for (const Table& t : root.tables("lattice")) read_lattice(t, w, disc_ids, names);
  for (const Table& t : root.tables("wall")) read_wall(t, w, wall_ids);
  IdMap id_to_tag;
  for (std::size_t i = 0; i < w.discs.size(); ++i) {
    id_to_tag[w.discs.id[i]] = static_cast<std::int32_t>(i);
  }
  for (const Table& t : root.tables("bond")) read_bond(t, w, id_to_tag);
  for (const Table& t : root.tables("bond_group")) read_bond_group(t, w, id_to_tag);
  std::set<std::int64_t> clump_ids;
  std::set<std::int32_t> in_clump;
  for (const Table& t : root.tables("clump")) read_clump(t, w, id_to_tag, clump_ids, in_clump, moving);
  for (const Table& t : root.tables("load")) read_load(t, w, id_to_tag);
  for (const Table& t : root.tables("velocity")) read_velocity(t, w, id_to_tag);
  std::map<std::int64_t, std::size_t> wall_index;
  for (std::size_t k = 0; k < w.walls.size(); ++k) wall_index[w.walls[k].id] = k;
  for (const Table& t : root.tables("servo")) read_servo(t, w, wall_index);
  for (const Table& t : root.tables("measure")) s.measures.push_back(read_measure(t));
  for (const Table& t : root.tables("monitor")) s.monitors.push_back(read_monitor(t, w, id_to_tag, s.run.output_every));
  root.finish();
  if (w.discs.size() == 0) throw InputError(file + ": disc: the scene has no discs");
  return s;
}

}  // namespace ts::dem
