#include "track/sample.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "common/csv.hpp"
#include "common/stage_runner.hpp"
#include "track/level_placement.hpp"

namespace ts::track {
namespace {

using dem::Vec2;
using dem::World;

// Walls, in creation order: base 0, left 1, right 2, plate 3.
constexpr std::size_t kLeft = 1, kRight = 2, kPlate = 3;
// The preparation's checkpoint (stage runner position, PrepState, the layer reports so far, the
// world's set-up at its last reconfigure, then World::save); 2: the DEM ledger's mass_change; 3: its lost term and lost discs; 4: the walls' surface ids; 5: the discs' extra reach.
constexpr char kMagic[9] = "TSSMPCK5";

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
  need(c.mass_scaling_dt >= 0.0, "preparation.mass_scaling_dt", "must be >= 0 (s; 0: no density scaling)");
  need(c.surface_range_d50 > 0.0, "preparation.surface_range_d50", "must be > 0 (in d50)");
  need(c.unit_weight_tolerance > 0.0, "preparation.unit_weight_tolerance", "must be > 0 (a fraction of the target)");
  try {
    c.psd.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("psd: ") + e.what());
  }
  need(c.psd.size.back() < c.width, "psd.sieve_mm", "the largest sieve must be smaller than the box width");
}

SurfaceProfile surface_profile(const World& w, double width, double d50) {
  SurfaceProfile p;
  const std::size_t n = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(width / d50)));
  p.column = width / static_cast<double>(n);
  p.top.assign(n, 0.0);
  const auto& d = w.discs;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double u = std::clamp(d.x[i] / p.column, 0.0, static_cast<double>(n) - 0.5);
    double& top = p.top[static_cast<std::size_t>(u)];
    top = std::max(top, d.y[i] + d.radius[i]);
  }
  p.min = *std::min_element(p.top.begin(), p.top.end());
  p.max = *std::max_element(p.top.begin(), p.top.end());
  p.mean = std::accumulate(p.top.begin(), p.top.end(), 0.0) / static_cast<double>(n);
  p.inner_min = 1e300;
  p.inner_max = -1e300;
  for (std::size_t k = 0; k < n; ++k) {
    const double x0 = static_cast<double>(k) * p.column, x1 = x0 + p.column;
    if (x0 < d50 - 1e-12 || x1 > width - d50 + 1e-12) continue;  // within one d50 of a wall
    p.inner_min = std::min(p.inner_min, p.top[k]);
    p.inner_max = std::max(p.inner_max, p.top[k]);
  }
  if (p.inner_min > p.inner_max) p.inner_min = p.min, p.inner_max = p.max;  // box under 3 d50
  return p;
}

namespace {

// Grains touching wall `index` (distinct grain ids of the discs in contact with it).
int grains_touching(const World& w, std::size_t index) {
  const std::int64_t id = w.walls[index].id;
  std::vector<std::int64_t> grains;
  std::vector<std::int64_t> grain_of_id;
  for (const dem::ContactView& v : w.contacts()) {
    if (!v.wall || v.j != id) continue;
    for (std::size_t i = 0; i < w.discs.size(); ++i) {
      if (w.discs.id[i] == v.i) grains.push_back(w.discs.grain[i]);
    }
  }
  std::sort(grains.begin(), grains.end());
  return static_cast<int>(std::unique(grains.begin(), grains.end()) - grains.begin());
}

// What the preparation carries beside the World (checkpointed with it).
struct PrepState {
  std::int64_t placed = 0;    // grains in the world
  double side_top = 0.0;      // m, top of the side walls (the released plate's height)
  double t0 = 0.0;            // s, start of the present settling
  double y = 0.0;             // m, plate height
  std::int64_t phase = 0;     // compaction: 0 press, 1 relax after a stalled press
  std::int64_t relax_from = 0;  // stage step where the present relaxation began
  std::int64_t deposit_settled = 0, last_settled = 0;
  double last_stall = 1e300;  // m, plate height where the last press of this lift stalled
  LayerReport lift;           // the lift in progress
  std::int64_t kind_steps[6] = {};  // steps by kind of stage (kStageKinds), for the profile
};

// Kinds of stage, for the step count by kind that the preparation logs at the end.
enum StageKind { kDeposit, kCompact, kHold, kRelease, kSettle, kProbe };
constexpr const char* kStageKinds[6] = {"deposit", "compact", "hold", "release", "settle", "probe"};

class Preparation {
 public:
  Preparation(const SampleConfig& c, World& w, SampleReport& r, std::function<void(const std::string&)> log)
      : c_(c), w_(w), r_(r), log_(std::move(log)) {}

  void draw();  // grains, their fills and the lifts (deterministic from the seed)
  void build_world();
  void add_stages(run::Runner& runner);
  void save(std::ostream& out) const;
  void load(std::istream& in);
  void measure();

 private:
  template <class Self, class IO>
  static void state_io(Self& p, IO& io);
  // Stage actions.
  void place_lift(int k);
  std::vector<std::size_t> lift_order(int k) const;
  bool settled(std::int64_t k);
  bool press_done(std::int64_t k);
  void end_lift(int k);
  void reconfigure();
  void step(int kind) {
    w_.step();
    ++s_.lift.steps;
    ++r_.steps;
    ++s_.kind_steps[kind];
  }
  int add_grain(std::size_t g, Vec2 at);
  int min_plate_grains() const {
    return std::max(1, static_cast<int>(std::floor(0.5 * c_.width / r_.d50_target)));
  }
  double plate_stress() const { return std::fabs(w_.walls[kPlate].force.y) / c_.width; }
  // A plate coming down at `speed` covers the gap to the first grain at 10 x that speed (a
  // fragment thrown up by a bond break would otherwise make it crawl down from high above).
  void approach(double speed) {
    const double vy = plate_stress() > 0.0 ? -speed : -10.0 * speed;
    if (w_.walls[kPlate].v1.y != vy) place_plate(w_.walls[kPlate].p1.y, vy);
  }
  void place_plate(double y, double vy) { w_.set_wall_nodes(kPlate, {0.0, y}, {c_.width, y}, {0.0, vy}, {0.0, vy}); }
  void prep_walls(double kn, double ks);

  const SampleConfig& c_;
  World& w_;
  SampleReport& r_;
  std::function<void(const std::string&)> log_;
  double rho_b_ = 0.0;
  std::vector<std::size_t> lift_end_;  // grains [lift_end_[k-1], lift_end_[k]) form lift k
  std::vector<double> lift_mass_;      // kg/m placed up to and including lift k
  PrepState s_;
  std::vector<double> grain_turn_;     // rad, the turn each placed grain was given to lie flat
  std::int64_t disc_id_ = 1;
  // The world's set-up at its last reconfigure (positions by disc tag, walls, friction): what a
  // resume rebuilds before World::load, so the derived tables (contact parameters, clump masses)
  // come out the same as in the uninterrupted run.
  std::vector<double> snap_x_, snap_y_;
  std::vector<dem::Wall> snap_walls_;
  double snap_friction_ = 0.0;
};

void Preparation::draw() {
  rho_b_ = c_.unit_weight / c_.gravity;  // bulk density, kg/m^3
  r_.grain_density = c_.grain_density > 0.0 ? c_.grain_density : rho_b_ / (1.0 - c_.porosity_2d);
  const double total_mass = rho_b_ * c_.width * c_.height;  // per metre of thickness
  std::mt19937_64 rng(c_.seed);
  std::vector<std::size_t> templates = c_.templates;
  if (templates.empty()) {
    templates.resize(grain_library().size());
    std::iota(templates.begin(), templates.end(), 0);
  }
  r_.grains = draw_grains(c_.psd, total_mass, r_.grain_density, templates, rng);
  r_.d50_target = c_.psd.size_at(0.5);
  r_.d50_sample = mass_median_size(r_.grains);
  for (const GrainSpec& g : r_.grains) r_.total_mass += g.mass;
  // Fill every grain once; the fill depends on the scaled, rotated outline.
  double outline_area = 0.0, disc_area = 0.0;
  for (const GrainSpec& g : r_.grains) {
    const Polygon p = grain_library()[g.template_index].outline.transformed(g.size, g.angle, {0.0, 0.0});
    r_.filled.push_back(fill_grain(p, c_.fill));
    outline_area += r_.filled.back().outline_area;
    disc_area += r_.filled.back().disc_area;
  }
  r_.disc_coverage = outline_area > 0.0 ? disc_area / outline_area : 0.0;
  r_.grain_position.assign(r_.grains.size(), {0.0, 0.0});
  grain_turn_.assign(r_.grains.size(), 0.0);
  // Lifts: grains (in drawn order) until the cumulative mass is nearest the lift's share.
  const int n_layers = static_cast<int>(std::ceil(c_.height / c_.layer - 1e-9));
  std::size_t next = 0;
  double mass = 0.0;
  for (int k = 0; k < n_layers; ++k) {
    const double target = rho_b_ * c_.width * std::min(c_.height, (k + 1) * c_.layer);
    while (next < r_.grains.size()) {
      const double m_next = r_.grains[next].mass;
      if (k + 1 < n_layers && mass + 0.5 * m_next > target) break;
      mass += m_next;
      ++next;
    }
    lift_end_.push_back(next);
    lift_mass_.push_back(mass);
  }
}

void Preparation::prep_walls(double kn, double ks) {
  for (dem::Wall& x : w_.walls) {
    x.kn = kn;
    x.ks = ks;
  }
}

void Preparation::build_world() {
  dem::Material m;
  m.name = "ballast";
  m.density = r_.grain_density;
  m.kn = c_.kn;
  m.ks = c_.ks;
  m.friction = c_.friction;
  w_.materials = {m};
  w_.settings.dt = 0.0;
  w_.settings.gravity = {0.0, -c_.gravity};
  w_.settings.local_damping = c_.local_damping;
  w_.settings.stiffness_mode = c_.stiffness_mode;
  w_.settings.track_energy = false;
  w_.settings.threads = c_.threads;
  // Density scaling (quasi-static preparation only): the small discs' inertial mass is raised
  // so that the step is mass_scaling_dt; gravity and the written scene keep the true masses.
  w_.settings.mass_scaling = c_.mass_scaling_dt > 0.0;
  w_.settings.mass_scaling_dt = c_.mass_scaling_dt;
  auto wall = [&](std::int64_t id, Vec2 a, Vec2 b, double friction) {
    dem::Wall x;
    x.id = id;
    x.p1 = a;
    x.p2 = b;
    x.kn = c_.wall_kn;
    x.ks = c_.wall_ks;
    x.friction = friction;
    w_.walls.push_back(x);
  };
  s_.side_top = c_.height + 0.5;
  wall(1, {0.0, 0.0}, {c_.width, 0.0}, c_.friction);  // base: rough (grains rest on sub-ballast)
  wall(2, {0.0, s_.side_top}, {0.0, 0.0}, c_.wall_friction);
  wall(3, {c_.width, 0.0}, {c_.width, s_.side_top}, c_.wall_friction);
  wall(4, {0.0, s_.side_top}, {c_.width, s_.side_top}, c_.wall_friction);  // plate
  // While preparing, the mould (base, sides, plate) is steel, as stiff as the grains: with the
  // box walls' 3e7 N/m, one 1.8 mm disc carrying a plate peak of a few tens of kN/m overlaps
  // a wall by half its radius. The configured wall stiffness is restored at the end.
  prep_walls(c_.kn, c_.ks);
}

// Adds one filled grain centred at `at`: its discs (carrying the outline's mass), and its
// bonds (every pair within the fill's touch tolerance) or its clump. Returns the disc count.
int Preparation::add_grain(std::size_t g, Vec2 at) {
  const FilledGrain& f = r_.filled[g];
  const std::int64_t grain_id = static_cast<std::int64_t>(g) + 1;
  const double scale = f.outline_area / f.disc_area;
  std::vector<std::int32_t> tags;
  tags.reserve(f.discs.size());
  for (const Circle& d : f.discs) {
    const double mass = r_.grain_density * scale * M_PI * d.r * d.r;
    const std::size_t i = w_.discs.add(disc_id_++, at.x + d.x, at.y + d.y, d.r, mass, 0, false);
    w_.discs.grain[i] = grain_id;
    tags.push_back(w_.discs.tag[i]);
  }
  if (c_.kind == GrainKind::Clumped) {
    w_.clumps.add(grain_id, tags);
    return static_cast<int>(f.discs.size());
  }
  for (std::size_t a = 0; a < f.discs.size(); ++a) {
    for (std::size_t b = a + 1; b < f.discs.size(); ++b) {
      const Circle &da = f.discs[a], &db = f.discs[b];
      if (std::hypot(da.x - db.x, da.y - db.y) - da.r - db.r > 1.01 * f.touch_tolerance) continue;
      // A per-bond stiffness (N/m) becomes stress per displacement with the bond's area.
      const double area = c_.bond_stiffness_per_bond ? dem::bond_area(c_.bond_radius_multiplier, da.r, db.r) : 1.0;
      w_.bonds.add(tags[a], tags[b], c_.bond_kn / area, c_.bond_ks / area, c_.bond_tensile, c_.bond_shear,
                   c_.bond_radius_multiplier, grain_id);
    }
  }
  return static_cast<int>(f.discs.size());
}

void Preparation::reconfigure() {
  w_.reconfigure();  // the first lift initializes; later ones keep the clock and the history
  const auto& d = w_.discs;
  snap_x_.assign(d.size(), 0.0);
  snap_y_.assign(d.size(), 0.0);
  for (std::size_t i = 0; i < d.size(); ++i) {
    snap_x_[static_cast<std::size_t>(d.tag[i])] = d.x[i];
    snap_y_[static_cast<std::size_t>(d.tag[i])] = d.y[i];
  }
  snap_walls_ = w_.walls;
  snap_friction_ = w_.materials[0].friction;
}

// The order a lift's grains are placed in: largest first, into the lowest spots; the smaller
// ones then fill the hollows left between them at the top, as the rake leaves a lift (ties in
// drawn order).
std::vector<std::size_t> Preparation::lift_order(int k) const {
  std::vector<std::size_t> order;
  const std::size_t first = k == 0 ? 0 : lift_end_[static_cast<std::size_t>(k - 1)];
  for (std::size_t g = first; g < lift_end_[static_cast<std::size_t>(k)]; ++g) order.push_back(g);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return r_.grains[a].size > r_.grains[b].size; });
  return order;
}

void Preparation::place_lift(int k) {
  s_.lift = LayerReport{};
  s_.lift.layer = k + 1;
  // A generator per lift, from the seed: placement needs no generator state in the checkpoint.
  std::seed_seq seq{static_cast<std::uint64_t>(c_.seed), static_cast<std::uint64_t>(k + 1)};
  std::mt19937_64 rng(seq);
  LevelPlacer placer(w_, c_.width);
  double top = 0.0;
  for (std::size_t g : lift_order(k)) {
    grain_turn_[g] = LevelPlacer::lay_flat(r_.filled[g], rng);
    r_.grains[g].angle += grain_turn_[g];
    const Vec2 at = placer.place(r_.filled[g], rng);
    for (const Circle& d : r_.filled[g].discs) top = std::max(top, at.y + d.y + d.r);
    r_.grain_position[g] = at;
    s_.lift.discs += add_grain(g, at);
    ++s_.lift.grains;
  }
  s_.placed = static_cast<std::int64_t>(lift_end_[static_cast<std::size_t>(k)]);
  s_.side_top = std::max(s_.side_top, top + 0.1);
  w_.walls[kLeft].p1 = {0.0, s_.side_top};
  w_.walls[kRight].p2 = {c_.width, s_.side_top};
  place_plate(s_.side_top, 0.0);
  w_.materials[0].friction = c_.deposition_friction;
  reconfigure();
  s_.t0 = w_.time();
}

// Every 200 steps of a settling: done once the rms disc speed is below settle_speed (after
// settle_min_time), or at settle_max_time (last_settled says which).
bool Preparation::settled(std::int64_t k) {
  if (k % 200 != 0) return false;
  const double t = w_.time() - s_.t0;
  if (t >= c_.settle_min_time && rms_speed(w_) < c_.settle_speed) {
    s_.last_settled = 1;
    return true;
  }
  s_.last_settled = 0;
  return t >= c_.settle_max_time;
}

// The plate comes down onto the lift until the stack has the target unit weight. A press that
// stalls at max_compaction_stress is counted, released and repeated (the jammed arches
// rearrange, as under the lab's vibrating plate), up to compaction_cycles presses.
bool Preparation::press_done(std::int64_t k) {
  LayerReport& L = s_.lift;
  if (s_.phase == 0) {
    approach(c_.compaction_speed);
    s_.y = w_.walls[kPlate].p1.y;
    const double sigma = plate_stress();
    L.plate_stress_max = std::max(L.plate_stress_max, sigma);
    // Reached when the mean surface (column tops) is down at the target height, so the unit
    // weight over the mean surface is the target (issue 16; a flat plate at the target height
    // would leave the hollows below it uncounted), and the plate bears on the whole surface:
    // at least one grain per two d50 of width (a lift placed denser than the target is still
    // pressed level). Checked every 50 steps.
    if (k % 50 == 0) {
      const SurfaceProfile p = surface_profile(w_, c_.width, r_.d50_target);
      if (p.mean <= L.target_top && grains_touching(w_, kPlate) >= min_plate_grains()) {
        L.reached = true;
        return true;
      }
    }
    if (sigma <= c_.max_compaction_stress) return false;
    ++L.stalled_presses;
    // Another press is worth it only while they make progress (0.5 mm deeper than the last).
    const bool progress = s_.y < s_.last_stall - 5e-4;
    s_.last_stall = s_.y;
    if (L.presses == c_.compaction_cycles || !progress) return true;
    place_plate(s_.side_top, 0.0);
    s_.phase = 1;
    s_.relax_from = k;
    s_.t0 = w_.time();
    return false;
  }
  if (!settled(k - s_.relax_from)) return false;
  ++L.presses;
  s_.phase = 0;
  s_.y = top_of_discs(w_) + 0.001;
  place_plate(s_.y, -c_.compaction_speed);
  return false;
}

void Preparation::end_lift(int k) {
  LayerReport& L = s_.lift;
  L.settled = s_.deposit_settled && s_.last_settled;
  const SurfaceProfile p = surface_profile(w_, c_.width, r_.d50_target);
  L.surface_min = p.min;
  L.surface_mean = p.mean;
  L.surface_max = p.max;
  L.unit_weight_mean_surface = c_.gravity * lift_mass_[static_cast<std::size_t>(k)] / (c_.width * p.mean);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "sample: lift %d/%zu: %d grains, %zu discs in all; plate %s %.4f m (target %.4f m) at "
                "up to %.3g kPa in %d press(es)%s, %d grains under it; surface %.1f/%.1f/%.1f mm "
                "(min/mean/max), %.4g kN/m^3 over the mean surface%s",
                L.layer, lift_end_.size(), L.grains, w_.discs.size(), L.reached ? "reached" : "stopped at",
                L.compacted_top, L.target_top, L.plate_stress_max / 1e3, L.presses,
                L.stalled_presses ? (" (" + std::to_string(L.stalled_presses) + " stalled above target)").c_str() : "",
                L.plate_grains, 1e3 * p.min, 1e3 * p.mean, 1e3 * p.max, L.unit_weight_mean_surface / 1e3,
                L.settled ? "" : " (not settled within settle_max_time)");
  log_(buf);
  if (!L.reached)
    log_("sample: warning: lift " + std::to_string(L.layer) + ": every press stopped above the target height at " +
         "max_compaction_stress; the lift is looser than the target");
  r_.layers.push_back(L);
}

void Preparation::add_stages(run::Runner& runner) {
  const int n = static_cast<int>(lift_end_.size());
  for (int k = 0; k < n; ++k) {
    const std::string lift = "lift " + std::to_string(k + 1) + ": ";
    run::Stage place;
    place.name = lift + "place";
    place.begin = [this, k] { place_lift(k); };
    runner.add(std::move(place));

    run::Stage deposit;  // 1. the lift falls under gravity onto the surface
    deposit.name = lift + "deposit";
    deposit.step = [this] { step(kDeposit); };
    deposit.done = [this](std::int64_t s) { return settled(s); };
    deposit.end = [this] {
      s_.deposit_settled = s_.last_settled;
      if (c_.preparation_friction != c_.deposition_friction) {
        w_.materials[0].friction = c_.preparation_friction;
        reconfigure();
      }
    };
    runner.add(std::move(deposit));

    run::Stage compact;  // 2. the plate presses the whole surface to the target height
    compact.name = lift + "compact";
    compact.begin = [this, k] {
      // From the grains' actual mass (a sample cannot hold a fraction of a grain).
      s_.lift.target_top = lift_mass_[static_cast<std::size_t>(k)] / (rho_b_ * c_.width);
      s_.lift.presses = 1;
      s_.phase = 0;
      s_.last_stall = 1e300;
      s_.y = top_of_discs(w_) + 0.001;
      place_plate(s_.y, -c_.compaction_speed);
    };
    compact.step = [this] { step(kCompact); };
    compact.done = [this](std::int64_t s) { return press_done(s); };
    compact.end = [this, k] {
      LayerReport& L = s_.lift;
      L.compacted_top = s_.y;
      L.plate_grains = grains_touching(w_, kPlate);
      L.unit_weight = c_.gravity * lift_mass_[static_cast<std::size_t>(k)] / (c_.width * s_.y);
      place_plate(s_.y, 0.0);
    };
    runner.add(std::move(compact));

    run::Stage hold;
    hold.name = lift + "hold";
    hold.steps = 1000;
    hold.step = [this] { step(kHold); };
    runner.add(std::move(hold));

    run::Stage release;  // 3. the plate is lifted and the lift relaxes
    release.name = lift + "release";
    release.begin = [this] {
      place_plate(s_.side_top, 0.0);
      s_.t0 = w_.time();
    };
    release.step = [this] { step(kRelease); };
    release.done = [this](std::int64_t s) { return settled(s); };
    release.end = [this, k] { end_lift(k); };
    runner.add(std::move(release));
  }
  run::Stage settle;  // real friction and wall stiffness back, settle
  settle.name = "settle";
  settle.begin = [this] {
    w_.materials[0].friction = c_.friction;
    prep_walls(c_.wall_kn, c_.wall_ks);
    reconfigure();
    place_plate(s_.side_top, 0.0);
    s_.t0 = w_.time();
  };
  settle.step = [this] { step(kSettle); };
  settle.done = [this](std::int64_t s) { return settled(s); };
  settle.end = [this] {
    if (!s_.last_settled) log_("sample: warning: the final settling with full friction did not finish");
  };
  runner.add(std::move(settle));

  run::Stage probe;  // a plate lowered slowly until it carries probe_stress finds the surface
  probe.name = "probe";
  probe.begin = [this] {
    s_.y = top_of_discs(w_) + 0.001;
    place_plate(s_.y, -0.2 * c_.compaction_speed);  // slow: the plate must not drive in
  };
  probe.step = [this] { step(kProbe); };
  probe.done = [this](std::int64_t) {
    approach(0.2 * c_.compaction_speed);
    s_.y = w_.walls[kPlate].p1.y;
    return plate_stress() >= c_.probe_stress || s_.y <= 0.0;
  };
  probe.end = [this] {
    place_plate(s_.y, 0.0);
    r_.probe_plate_grains = grains_touching(w_, kPlate);
  };
  runner.add(std::move(probe));
}

// The preparation's checkpointed members, listed once for save and load.
template <class Self, class IO>
void Preparation::state_io(Self& p, IO& io) {
  io.pod(p.s_);
  io.vec(p.r_.layers);
  io.vec(p.r_.grain_position);
  io.vec(p.grain_turn_);
  io.pod(p.r_.steps);
  io.pod(p.r_.probe_plate_grains);
  io.vec(p.snap_x_);
  io.vec(p.snap_y_);
  io.vec(p.snap_walls_);
  io.pod(p.snap_friction_);
}

void Preparation::save(std::ostream& out) const {
  io::BinaryWriter b{out};
  state_io(*this, b);
  w_.save(out);
}

// Rebuilds the world as it was at its last reconfigure (the grains placed so far at the
// positions they had then, the walls and friction of then), initializes it, and loads the
// checkpointed state over it.
void Preparation::load(std::istream& in) {
  io::BinaryReader b{in};
  state_io(*this, b);
  if (s_.placed < 0 || static_cast<std::size_t>(s_.placed) > r_.grains.size() ||
      r_.grain_position.size() != r_.grains.size() || snap_walls_.size() != w_.walls.size())
    throw std::runtime_error("checkpoint: the sample's state does not fit this configuration");
  if (grain_turn_.size() != r_.grains.size())
    throw std::runtime_error("checkpoint: the sample's state does not fit this configuration");
  // The lifts placed so far, their grains in the order they were placed (disc tags follow it).
  for (int k = 0; k < static_cast<int>(lift_end_.size()) && lift_end_[static_cast<std::size_t>(k)] <= static_cast<std::size_t>(s_.placed); ++k) {
    for (std::size_t g : lift_order(k)) {
      turn_fill(r_.filled[g], grain_turn_[g]);
      r_.grains[g].angle += grain_turn_[g];
      add_grain(g, r_.grain_position[g]);
    }
  }
  if (snap_x_.size() != w_.discs.size() || snap_y_.size() != w_.discs.size())
    throw std::runtime_error("checkpoint: the sample's disc count differs from this configuration");
  w_.discs.x = snap_x_;  // a fresh world holds its discs in creation (tag) order
  w_.discs.y = snap_y_;
  w_.walls = snap_walls_;
  w_.materials[0].friction = snap_friction_;
  if (s_.placed > 0) {
    w_.initialize();
    w_.load(in);
  }
}

// The sample as a person would check it (issue 16): the surface profile, the unit weight over
// the mean surface and over a central window, the grains under the plate; then the verdict.
void Preparation::measure() {
  r_.surface_height = s_.y;
  r_.unit_weight = c_.gravity * r_.total_mass / (c_.width * s_.y);
  r_.porosity = 1.0 - r_.unit_weight / (r_.grain_density * c_.gravity);
  r_.surface = surface_profile(w_, c_.width, r_.d50_target);
  const double rho_s_g = r_.grain_density * c_.gravity;
  r_.unit_weight_mean_surface = c_.gravity * r_.total_mass / (c_.width * r_.surface.mean);
  r_.porosity_mean_surface = 1.0 - r_.unit_weight_mean_surface / rho_s_g;
  // Central window x in [W/4, 3W/4]: the discs' mass by centres, over the window's mean column top.
  const double x0 = 0.25 * c_.width, x1 = 0.75 * c_.width;
  double m = 0.0, top = 0.0;
  int cols = 0;
  for (std::size_t i = 0; i < w_.discs.size(); ++i)
    if (w_.discs.x[i] >= x0 && w_.discs.x[i] < x1) m += w_.discs.mass[i];
  for (std::size_t k = 0; k < r_.surface.top.size(); ++k) {
    const double xc = (static_cast<double>(k) + 0.5) * r_.surface.column;
    if (xc >= x0 && xc < x1) top += r_.surface.top[k], ++cols;
  }
  if (cols > 0 && top > 0.0) {
    r_.unit_weight_central = c_.gravity * m / ((x1 - x0) * top / cols);
    r_.porosity_central = 1.0 - r_.unit_weight_central / rho_s_g;
  }
  r_.plate_grains = r_.layers.empty() ? 0 : r_.layers.back().plate_grains;
  r_.discs = w_.discs.size();
  r_.bonds = w_.bonds.size();
  r_.bonds_broken = w_.bonds.count(dem::BondBreak::Tension) + w_.bonds.count(dem::BondBreak::Shear);
  r_.dt = w_.dt();
  const double range = r_.surface.inner_range(), limit = c_.surface_range_d50 * r_.d50_target;
  const double miss = r_.unit_weight_mean_surface / c_.unit_weight - 1.0;
  char buf[300];
  r_.not_prepared.clear();
  if (range > limit) {
    std::snprintf(buf, sizeof buf, "surface range %.1f mm away from the walls exceeds %.1f mm (%.3g d50); ",
                  1e3 * range, 1e3 * limit, c_.surface_range_d50);
    r_.not_prepared += buf;
  }
  if (std::fabs(miss) > c_.unit_weight_tolerance) {
    std::snprintf(buf, sizeof buf, "unit weight over the mean surface %.4g kN/m^3 is %+.1f %% off the target %.4g; ",
                  r_.unit_weight_mean_surface / 1e3, 100.0 * miss, c_.unit_weight / 1e3);
    r_.not_prepared += buf;
  }
  if (!r_.not_prepared.empty()) r_.not_prepared.resize(r_.not_prepared.size() - 2);
  r_.prepared = r_.not_prepared.empty();
  std::snprintf(buf, sizeof buf,
                "sample: surface %.1f/%.1f/%.1f mm (min/mean/max; range %.1f mm away from the walls), "
                "probe plate at %.4f m on %d grains; unit weight %.4g kN/m^3 over the mean surface (target %.4g), "
                "%.4g in the central half, porosity %.3f",
                1e3 * r_.surface.min, 1e3 * r_.surface.mean, 1e3 * r_.surface.max, 1e3 * range, r_.surface_height,
                r_.probe_plate_grains, r_.unit_weight_mean_surface / 1e3, c_.unit_weight / 1e3,
                r_.unit_weight_central / 1e3, r_.porosity_mean_surface);
  log_(buf);
  std::string prof = "sample: steps by stage:";
  for (int k = 0; k < 6; ++k) prof += std::string(" ") + kStageKinds[k] + " " + std::to_string(s_.kind_steps[k]);
  std::snprintf(buf, sizeof buf, "; dt %.3g s, %zu discs", w_.dt(), w_.discs.size());
  log_(prof + buf);
}

// Fingerprint of what a checkpoint was written for beyond the input file: every setting the
// run depends on (a --seed on the command line, defaults without a file).
std::string config_digest(const SampleConfig& c) {
  std::ostringstream o;
  o.precision(17);
  o << c.width << ' ' << c.height << ' ' << c.layer << ' ' << c.unit_weight << ' ' << c.grain_density << ' '
    << c.seed << ' ' << static_cast<int>(c.kind) << ' ' << c.templates.size() << ' ' << c.psd.size.size() << ' '
    << c.kn << ' ' << c.friction << ' ' << c.compaction_speed << ' ' << c.settle_max_time;
  return o.str();
}

}  // namespace

SampleReport prepare_sample(const SampleConfig& c, World& w, const std::function<void(const std::string&)>& log_fn,
                            const PrepareOptions& options, bool* finished) {
  validate(c);
  if (w.discs.size() != 0 || !w.walls.empty()) throw std::invalid_argument("prepare_sample: the world must be empty");
  SampleReport r;
  Preparation prep(c, w, r, [&](const std::string& s) {
    if (log_fn) log_fn(s);
  });
  prep.draw();
  prep.build_world();
  run::Options ro;
  ro.dir = options.dir;
  ro.magic = options.dir.empty() ? nullptr : kMagic;
  ro.checkpoint = options.checkpoint;
  if (!options.dir.empty()) ro.checkpoint.fingerprint += "|" + config_digest(c);
  ro.checkpoint_every = options.checkpoint.every;
  ro.save = [&](std::ostream& o) { prep.save(o); };
  ro.load = [&](std::istream& in) { prep.load(in); };
  // The lifts log their own lines; the runner's progress line needs a known total.
  ro.progress = "";
  run::Runner runner(ro);
  prep.add_stages(runner);
  const run::Result rr = runner.run();
  r.wall_seconds = rr.seconds;
  if (finished) *finished = rr.finished;
  if (rr.finished) prep.measure();
  return r;
}

}  // namespace ts::track
