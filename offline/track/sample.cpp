#include "track/sample.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <stdexcept>

#include "common/csv.hpp"

namespace ts::track {
namespace {

using dem::Vec2;
using dem::World;

// Walls, in creation order: base 0, left 1, right 2, plate 3.
constexpr std::size_t kLeft = 1, kRight = 2, kPlate = 3;

void need(bool ok, const std::string& key, const std::string& what) {
  if (!ok) throw std::invalid_argument(key + ": " + what);
}

double top_of_discs(const World& w) {
  double top = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) top = std::max(top, w.discs.y[i] + w.discs.radius[i]);
  return top;
}

double rms_speed(const World& w) {
  double v2 = 0.0;
  const auto& d = w.discs;
  for (std::size_t i = 0; i < d.size(); ++i) v2 += d.vx[i] * d.vx[i] + d.vy[i] * d.vy[i];
  return d.size() ? std::sqrt(v2 / static_cast<double>(d.size())) : 0.0;
}

double plate_stress(const World& w, double width) { return std::fabs(w.walls[kPlate].force.y) / width; }

void place_plate(World& w, double y, double vy, double width) {
  w.set_wall_nodes(kPlate, {0.0, y}, {width, y}, {0.0, vy}, {0.0, vy});
}

// Runs until the rms disc speed is below settle_speed (after settle_min_time) or until
// settle_max_time. Returns whether it settled.
bool settle(World& w, const SampleConfig& c, std::int64_t& steps) {
  const double t0 = w.time();
  while (w.time() - t0 < c.settle_max_time) {
    w.run(200);
    steps += 200;
    if (w.time() - t0 >= c.settle_min_time && rms_speed(w) < c.settle_speed) return true;
  }
  return false;
}

// Adds one filled grain centred at `at`: its discs (carrying the outline's mass), and its
// bonds (every pair within the fill's touch tolerance) or its clump. Returns the disc count.
int add_grain(World& w, const SampleConfig& c, const FilledGrain& f, Vec2 at, std::int64_t grain_id,
              double grain_density, std::int64_t& next_disc_id) {
  const double scale = f.outline_area / f.disc_area;
  std::vector<std::int32_t> tags;
  tags.reserve(f.discs.size());
  for (const Circle& d : f.discs) {
    const double mass = grain_density * scale * M_PI * d.r * d.r;
    const std::size_t i = w.discs.add(next_disc_id++, at.x + d.x, at.y + d.y, d.r, mass, 0, false);
    w.discs.grain[i] = grain_id;
    tags.push_back(w.discs.tag[i]);
  }
  if (c.kind == GrainKind::Clumped) {
    w.clumps.add(grain_id, tags);
    return static_cast<int>(f.discs.size());
  }
  for (std::size_t a = 0; a < f.discs.size(); ++a) {
    for (std::size_t b = a + 1; b < f.discs.size(); ++b) {
      const Circle &da = f.discs[a], &db = f.discs[b];
      if (std::hypot(da.x - db.x, da.y - db.y) - da.r - db.r > 1.01 * f.touch_tolerance) continue;
      // A per-bond stiffness (N/m) becomes stress per displacement with the bond's area.
      const double area = c.bond_stiffness_per_bond ? dem::bond_area(c.bond_radius_multiplier, da.r, db.r) : 1.0;
      w.bonds.add(tags[a], tags[b], c.bond_kn / area, c.bond_ks / area, c.bond_tensile, c.bond_shear,
                  c.bond_radius_multiplier, grain_id);
    }
  }
  return static_cast<int>(f.discs.size());
}

}  // namespace

void validate(const SampleConfig& c) {
  need(c.width > 0.0, "sample.width", "must be > 0 (m)");
  need(c.height > 0.0, "sample.height", "must be > 0 (m)");
  need(c.layer > 0.0 && c.layer <= c.height, "sample.layer", "must be > 0 and at most the height (m)");
  need(c.unit_weight > 0.0, "sample.unit_weight", "must be > 0 (N/m^3)");
  need(c.grain_density >= 0.0, "sample.grain_density", "must be > 0 (kg/m^3), or 0 for the 2D-equivalent value");
  need(c.porosity_2d > 0.0 && c.porosity_2d < 1.0, "sample.porosity_2d", "must be in (0, 1)");
  need(c.gravity > 0.0, "sample.gravity", "must be > 0 (m/s^2)");
  if (c.grain_density > 0.0) {
    need(c.unit_weight / c.gravity < c.grain_density, "sample.unit_weight",
         "a bulk unit weight at or above the grain's own (rho_s g) is impossible");
  }
  need(c.fill.r_min > 0.0 && c.fill.r_max >= c.fill.r_min, "fill.r_min",
       "need 0 < r_min <= r_max (m)");
  need(c.kn > 0.0 && c.ks >= 0.0, "material.kn", "stiffnesses must be > 0 (N/m)");
  need(c.friction >= 0.0, "material.friction", "must be >= 0");
  need(c.wall_kn > 0.0 && c.wall_ks >= 0.0, "walls.kn", "stiffnesses must be > 0 (N/m)");
  need(c.bond_kn > 0.0 && c.bond_ks > 0.0, "bonds.kn", "bond stiffnesses must be > 0");
  need(c.bond_tensile > 0.0 && c.bond_shear > 0.0, "bonds.tensile_strength", "strengths must be > 0 (Pa)");
  need(c.bond_radius_multiplier > 0.0 && c.bond_radius_multiplier <= 1.0, "bonds.radius_multiplier",
       "must be in (0, 1]");
  need(c.preparation_friction >= 0.0, "preparation.friction", "must be >= 0");
  need(c.deposition_friction >= 0.0, "preparation.deposition_friction", "must be >= 0");
  need(c.local_damping >= 0.0 && c.local_damping < 1.0, "preparation.local_damping", "must be in [0, 1)");
  need(c.compaction_speed > 0.0, "preparation.compaction_speed", "must be > 0 (m/s)");
  need(c.max_compaction_stress > 0.0, "preparation.max_compaction_stress", "must be > 0 (Pa)");
  need(c.compaction_cycles >= 1, "preparation.compaction_cycles", "must be >= 1");
  need(c.probe_stress > 0.0, "preparation.probe_stress", "must be > 0 (Pa)");
  need(c.settle_speed > 0.0, "preparation.settle_speed", "must be > 0 (m/s)");
  need(c.settle_max_time > c.settle_min_time && c.settle_min_time >= 0.0, "preparation.settle_max_time",
       "must exceed settle_min_time (s)");
  try {
    c.psd.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("psd: ") + e.what());
  }
  need(c.psd.size.back() < c.width, "psd.sieve_mm", "the largest sieve must be smaller than the box width");
}

SampleReport prepare_sample(const SampleConfig& c, World& w,
                            const std::function<void(const std::string&)>& log_fn) {
  validate(c);
  if (w.discs.size() != 0 || !w.walls.empty()) throw std::invalid_argument("prepare_sample: the world must be empty");
  auto log = [&](const std::string& s) {
    if (log_fn) log_fn(s);
  };
  SampleReport r;
  const double rho_b = c.unit_weight / c.gravity;  // bulk density, kg/m^3
  r.grain_density = c.grain_density > 0.0 ? c.grain_density : rho_b / (1.0 - c.porosity_2d);
  const double total_mass = rho_b * c.width * c.height;  // per metre of thickness

  std::mt19937_64 rng(c.seed);
  std::vector<std::size_t> templates = c.templates;
  if (templates.empty()) {
    templates.resize(grain_library().size());
    std::iota(templates.begin(), templates.end(), 0);
  }
  r.grains = draw_grains(c.psd, total_mass, r.grain_density, templates, rng);
  r.d50_target = c.psd.size_at(0.5);
  r.d50_sample = mass_median_size(r.grains);
  for (const GrainSpec& g : r.grains) r.total_mass += g.mass;

  // Fill every grain once; the fill depends on the scaled, rotated outline.
  double outline_area = 0.0, disc_area = 0.0;
  for (const GrainSpec& g : r.grains) {
    const Polygon p = grain_library()[g.template_index].outline.transformed(g.size, g.angle, {0.0, 0.0});
    r.filled.push_back(fill_grain(p, c.fill));
    outline_area += r.filled.back().outline_area;
    disc_area += r.filled.back().disc_area;
  }
  r.disc_coverage = outline_area > 0.0 ? disc_area / outline_area : 0.0;
  r.grain_position.assign(r.grains.size(), {0.0, 0.0});

  // World: one material, a box (base, two sides) and a compaction plate.
  dem::Material m;
  m.name = "ballast";
  m.density = r.grain_density;
  m.kn = c.kn;
  m.ks = c.ks;
  m.friction = c.friction;
  w.materials = {m};
  w.settings.dt = 0.0;
  w.settings.gravity = {0.0, -c.gravity};
  w.settings.local_damping = c.local_damping;
  w.settings.stiffness_mode = c.stiffness_mode;
  w.settings.track_energy = false;
  w.settings.threads = c.threads;
  auto wall = [&](std::int64_t id, Vec2 a, Vec2 b, double friction) {
    dem::Wall x;
    x.id = id;
    x.p1 = a;
    x.p2 = b;
    x.kn = c.wall_kn;
    x.ks = c.wall_ks;
    x.friction = friction;
    w.walls.push_back(x);
  };
  double side_top = c.height + 0.5;
  wall(1, {0.0, 0.0}, {c.width, 0.0}, c.friction);  // base: rough (grains rest on sub-ballast)
  wall(2, {0.0, side_top}, {0.0, 0.0}, c.wall_friction);
  wall(3, {c.width, 0.0}, {c.width, side_top}, c.wall_friction);
  wall(4, {0.0, side_top}, {c.width, side_top}, c.wall_friction);  // plate
  // While preparing, the mould (base, sides, plate) is steel, as stiff as the grains: with the
  // box walls' 3e7 N/m, one 1.8 mm disc carrying a plate peak of a few tens of kN/m overlaps
  // a wall by half its radius. The configured wall stiffness is restored at the end.
  for (dem::Wall& x : w.walls) {
    x.kn = c.kn;
    x.ks = c.ks;
  }

  const int n_layers = static_cast<int>(std::ceil(c.height / c.layer - 1e-9));
  std::size_t next = 0;
  double mass_so_far = 0.0;
  std::int64_t disc_id = 1;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < n_layers; ++k) {
    LayerReport L;
    L.layer = k + 1;
    const double lift_top = std::min(c.height, (k + 1) * c.layer);
    const double lift_mass = rho_b * c.width * lift_top;  // cumulative target
    // Grains of this lift: until the cumulative mass is nearest the lift's share.
    std::vector<std::size_t> lift;
    while (next < r.grains.size()) {
      const double m_next = r.grains[next].mass;
      if (k + 1 < n_layers && mass_so_far + 0.5 * m_next > lift_mass) break;
      mass_so_far += m_next;
      lift.push_back(next++);
    }
    // Rain zone: grains stacked loosely above the surface by their circumscribed circles.
    const double surface = k == 0 ? 0.0 : top_of_discs(w);
    std::vector<Vec2> centre;
    std::vector<double> radius;
    double rain_top = surface;
    for (std::size_t g : lift) {
      double R = 0.0;
      for (const Circle& d : r.filled[g].discs) R = std::max(R, std::hypot(d.x, d.y) + d.r);
      if (2.0 * R >= c.width) throw std::invalid_argument("sample.width: a grain of " +
                                                          std::to_string(2.0 * R) + " m does not fit the box");
      const double x = R + (c.width - 2.0 * R) * U(rng);
      double y = surface + R + 0.002;
      for (bool clash = true; clash;) {
        clash = false;
        for (std::size_t q = 0; q < centre.size(); ++q) {
          if (std::hypot(centre[q].x - x, centre[q].y - y) < R + radius[q] + 0.001) {
            clash = true;
            y += 0.25 * R;
            break;
          }
        }
      }
      centre.push_back({x, y});
      radius.push_back(R);
      rain_top = std::max(rain_top, y + R);
      r.grain_position[g] = {x, y};
      L.discs += add_grain(w, c, r.filled[g], {x, y}, static_cast<std::int64_t>(g) + 1, r.grain_density, disc_id);
    }
    L.grains = static_cast<int>(lift.size());
    side_top = std::max(side_top, rain_top + 0.1);
    w.walls[kLeft].p1 = {0.0, side_top};
    w.walls[kRight].p2 = {c.width, side_top};
    w.walls[kPlate].p1 = {0.0, side_top};
    w.walls[kPlate].p2 = {c.width, side_top};
    w.walls[kPlate].v1 = w.walls[kPlate].v2 = {0.0, 0.0};
    w.materials[0].friction = c.deposition_friction;
    w.reconfigure();  // the first lift initializes; later ones keep the clock and the history
    r.dt = w.dt();

    // 1. Deposit under gravity.
    bool settled = settle(w, c, L.steps);
    if (c.preparation_friction != c.deposition_friction) {
      w.materials[0].friction = c.preparation_friction;
      w.reconfigure();
    }
    // 2. Compact: the plate comes down onto the lift until the stack has the target unit weight.
    // From the grains' actual mass (a sample cannot hold a fraction of a grain).
    L.target_top = mass_so_far / (rho_b * c.width);
    // A press that stalls at max_compaction_stress is released and repeated (the jammed
    // arches rearrange, as under the lab's vibrating plate), up to compaction_cycles presses.
    double y = top_of_discs(w) + 0.001;
    for (L.presses = 1; L.presses <= c.compaction_cycles; ++L.presses) {
      y = std::min(y, top_of_discs(w) + 0.001);
      place_plate(w, y, -c.compaction_speed, c.width);
      while (true) {
        w.step();
        ++L.steps;
        y = w.walls[kPlate].p1.y;
        const double s = plate_stress(w, c.width);
        L.plate_stress_max = std::max(L.plate_stress_max, s);
        if (y <= L.target_top) {
          L.reached = true;
          break;
        }
        if (s > c.max_compaction_stress) break;
      }
      if (L.reached || L.presses == c.compaction_cycles) break;
      place_plate(w, side_top, 0.0, c.width);
      std::int64_t relax = 0;
      settle(w, c, relax);
      L.steps += relax;
      y = side_top;
    }
    L.compacted_top = y;
    L.unit_weight = c.gravity * mass_so_far / (c.width * y);
    place_plate(w, y, 0.0, c.width);
    w.run(1000);  // hold
    L.steps += 1000;
    // 3. Release and let the lift relax.
    place_plate(w, side_top, 0.0, c.width);
    settled = settle(w, c, L.steps) && settled;
    L.settled = settled;
    r.steps += L.steps;
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "sample: lift %d/%d: %d grains, %zu discs in all; plate %s %.4f m (target %.4f m) at "
                  "up to %.3g kPa in %d press(es); %.4g kN/m^3%s",
                  L.layer, n_layers, L.grains, w.discs.size(), L.reached ? "reached" : "stopped at",
                  L.compacted_top, L.target_top, L.plate_stress_max / 1e3, L.presses, L.unit_weight / 1e3,
                  L.settled ? "" : " (not settled within settle_max_time)");
    log(buf);
    r.layers.push_back(L);
  }
  // Real friction and wall stiffness back, settle, then probe.
  w.materials[0].friction = c.friction;
  for (dem::Wall& x : w.walls) {
    x.kn = c.wall_kn;
    x.ks = c.wall_ks;
  }
  w.reconfigure();
  place_plate(w, side_top, 0.0, c.width);
  std::int64_t final_steps = 0;
  const bool final_settled = settle(w, c, final_steps);
  r.steps += final_steps;
  if (!final_settled) log("sample: warning: the final settling with full friction did not finish");
  // Probe: a plate lowered slowly until it carries probe_stress measures the surface height.
  double y = top_of_discs(w) + 0.001;
  place_plate(w, y, -0.2 * c.compaction_speed, c.width);
  while (plate_stress(w, c.width) < c.probe_stress && y > 0.0) {
    w.step();
    ++r.steps;
    y = w.walls[kPlate].p1.y;
  }
  place_plate(w, y, 0.0, c.width);
  r.surface_height = y;
  r.unit_weight = c.gravity * r.total_mass / (c.width * y);
  r.porosity = 1.0 - r.unit_weight / (r.grain_density * c.gravity);
  r.discs = w.discs.size();
  r.bonds = w.bonds.size();
  r.bonds_broken = w.bonds.size() - w.bonds.intact();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "sample: surface at %.4f m; unit weight %.4g kN/m^3 (target %.4g), porosity %.3f, "
                "d50 %.2f mm (target %.2f), %zu grains, %zu discs, %zu bonds (%zu broken)",
                r.surface_height, r.unit_weight / 1e3, c.unit_weight / 1e3, r.porosity,
                r.d50_sample * 1e3, r.d50_target * 1e3, r.grains.size(), r.discs, r.bonds, r.bonds_broken);
  log(buf);
  return r;
}

void write_sample(const std::string& dir, const SampleConfig& c, const World& w, const SampleReport& r) {
  std::filesystem::create_directories(dir);
  {
    io::CsvWriter g(dir + "/grains.csv",
                    "grain,template,size_mm,angle_rad,mass_kg_per_m,outline_area_m2,disc_area_m2,discs,x,y");
    for (std::size_t k = 0; k < r.grains.size(); ++k) {
      g << static_cast<std::int64_t>(k + 1) << grain_library()[r.grains[k].template_index].name
        << r.grains[k].size * 1e3 << r.grains[k].angle << r.grains[k].mass << r.filled[k].outline_area
        << r.filled[k].disc_area << static_cast<std::int64_t>(r.filled[k].discs.size())
        << r.grain_position[k].x << r.grain_position[k].y;
      g.end_row();
    }
  }
  {
    io::CsvWriter p(dir + "/psd.csv", "sieve_mm,target_passing_pct,sample_passing_pct");
    for (std::size_t k = 0; k < c.psd.size.size(); ++k) {
      p << c.psd.size[k] * 1e3 << 100.0 * c.psd.passing[k] << 100.0 * mass_passing(r.grains, c.psd.size[k]);
      p.end_row();
    }
  }
  {
    io::CsvWriter l(dir + "/layers.csv",
                    "layer,grains,discs,target_top_m,compacted_top_m,plate_stress_max_pa,presses,reached,"
                    "settled,unit_weight_n_per_m3,steps");
    for (const LayerReport& L : r.layers) {
      l << L.layer << L.grains << L.discs << L.target_top << L.compacted_top << L.plate_stress_max << L.presses
        << (L.reached ? 1 : 0) << (L.settled ? 1 : 0) << L.unit_weight << L.steps;
      l.end_row();
    }
  }
  {
    std::ofstream j(dir + "/sample.json");
    j.precision(10);
    j << "{\n  \"unit_weight_target_n_per_m3\": " << c.unit_weight << ",\n  \"unit_weight_n_per_m3\": "
      << r.unit_weight << ",\n  \"porosity\": " << r.porosity << ",\n  \"grain_density_kg_per_m3\": "
      << r.grain_density << ",\n  \"surface_height_m\": " << r.surface_height << ",\n  \"width_m\": "
      << c.width << ",\n  \"d50_target_mm\": " << r.d50_target * 1e3 << ",\n  \"d50_sample_mm\": "
      << r.d50_sample * 1e3 << ",\n  \"grains\": " << r.grains.size() << ",\n  \"discs\": " << r.discs
      << ",\n  \"bonds\": " << r.bonds << ",\n  \"bonds_broken\": " << r.bonds_broken
      << ",\n  \"disc_coverage\": " << r.disc_coverage << ",\n  \"mass_kg_per_m\": " << r.total_mass
      << ",\n  \"steps\": " << r.steps << ",\n  \"dt_s\": " << r.dt << ",\n  \"seed\": " << c.seed
      << ",\n  \"kind\": \"" << (c.kind == GrainKind::Bonded ? "bonded" : "clumped") << "\"\n}\n";
  }
  // The sample as a scene: discs (with their masses), bonds, clumps, the box and the plate at
  // rest on the surface. Numbers are written to round-trip exactly.
  std::ofstream s(dir + "/sample.toml");
  s.precision(17);
  s << "# Ballast sample generated by tracksettle-offline sample (seed " << c.seed << ").\n"
    << "# Unit weight " << r.unit_weight << " N/m^3, porosity " << r.porosity << ", d50 "
    << r.d50_sample * 1e3 << " mm.\n\n[solver]\ndt = \"auto\"\nsteps = 10000\ngravity = [0.0, "
    << -c.gravity << "]\nlocal_damping = " << c.local_damping << "\nstiffness_mode = \""
    << (c.stiffness_mode == dem::StiffnessMode::Ball ? "ball" : "contact") << "\"\noutput_every = 1000\n\n";
  s << "[[material]]\nname = \"ballast\"\ndensity = " << r.grain_density << "\nkn = " << c.kn << "\nks = "
    << c.ks << "\nfriction = " << c.friction << "\n\n";
  const auto& d = w.discs;
  std::vector<std::size_t> order(d.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d.id[a] < d.id[b]; });
  for (std::size_t i : order) {
    s << "[[disc]]\nid = " << d.id[i] << "\nx = " << d.x[i] << "\ny = " << d.y[i] << "\nr = " << d.radius[i]
      << "\nmaterial = \"ballast\"\nmass = " << d.mass[i] << "\ngrain = " << d.grain[i] << "\n";
  }
  for (const dem::Wall& x : w.walls) {
    s << "\n[[wall]]\nid = " << x.id << "\nx1 = " << x.p1.x << "\ny1 = " << x.p1.y << "\nx2 = " << x.p2.x
      << "\ny2 = " << x.p2.y << "\nkn = " << x.kn << "\nks = " << x.ks << "\nfriction = " << x.friction << "\n";
  }
  std::vector<std::int64_t> id_of_tag(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) id_of_tag[static_cast<std::size_t>(d.tag[i])] = d.id[i];
  const auto& b = w.bonds;
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (b.state[k]) continue;
    // Stiffness as stored: N/m^3 (a per-bond reading was converted when the bond was made).
    // A grain's bonds join discs within the fill's touch tolerance, not only touching ones:
    // the bond's present gap is stated so the scene reader accepts it.
    const std::size_t ia = w.index_of_tag(b.tag_a[k]), ib = w.index_of_tag(b.tag_b[k]);
    const double gap = std::hypot(d.x[ib] - d.x[ia], d.y[ib] - d.y[ia]) - d.radius[ia] - d.radius[ib];
    s << "\n[[bond]]\na = " << id_of_tag[static_cast<std::size_t>(b.tag_a[k])]
      << "\nb = " << id_of_tag[static_cast<std::size_t>(b.tag_b[k])] << "\nkn = " << b.kn[k] << "\nks = " << b.ks[k]
      << "\ntensile_strength = " << b.tensile_strength[k] << "\nshear_strength = " << b.shear_strength[k]
      << "\nradius_multiplier = " << b.radius_multiplier[k] << "\ngrain = " << b.grain[k];
    if (gap > 1e-9) s << "\ngap = " << gap * (1.0 + 1e-9) + 1e-12;
    s << "\n";
  }
  const auto& cl = w.clumps;
  for (std::size_t k = 0; k < cl.size(); ++k) {
    s << "\n[[clump]]\nid = " << cl.id[k] << "\ndiscs = [";
    for (std::int32_t m = cl.member_start[k]; m < cl.member_start[k + 1]; ++m) {
      s << (m > cl.member_start[k] ? ", " : "") << id_of_tag[static_cast<std::size_t>(cl.member_tag[static_cast<std::size_t>(m)])];
    }
    s << "]\n";
  }
  if (!s) throw std::runtime_error(dir + "/sample.toml: write failed");
}

}  // namespace ts::track
