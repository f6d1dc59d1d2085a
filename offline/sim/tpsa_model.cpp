// Building the TPSA model from its config, its measurements and its checkpointed state.
#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>

#include "common/checkpoint.hpp"
#include "common/input.hpp"
#include "dem/scene.hpp"
#include "sim/tpsa.hpp"

namespace ts::sim {
namespace {

// The walls `tracksettle-offline sample` writes: base, left, right, plate (track/sample.cpp).
constexpr std::int64_t kBaseId = 1, kLeftId = 2, kRightId = 3, kPlateId = 4;

std::size_t wall_index(const dem::World& w, std::int64_t id, const std::string& sample) {
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    if (w.walls[k].id == id) return k;
  throw io::InputError(sample + ": not a sample of tracksettle-offline sample (it needs walls 1-4: base, left, right, plate)");
}

}  // namespace

TpsaModel::TpsaModel(const TrackConfig& c, int threads) {
  auto fail = [&](const std::string& key, const std::string& what) { throw io::InputError(c.file + ": " + key + ": " + what); };
  dem::Scene scene = dem::load_scene(c.sample);
  w_ = std::make_unique<dem::World>(std::move(scene.world));
  dem::World& w = *w_;
  if (w.discs.size() == 0) fail("sample", "the sample has no discs");
  const std::size_t left = wall_index(w, kLeftId, c.sample), right = wall_index(w, kRightId, c.sample);
  const double surface = w.walls[wall_index(w, kPlateId, c.sample)].p1.y;
  (void)wall_index(w, kBaseId, c.sample);
  width_ = w.walls[right].p1.x - w.walls[left].p1.x;
  if (std::fabs(w.walls[left].p1.x) > 1e-9) fail("sample", "the sample's box must start at x = 0");
  if (std::fabs(surface - c.ballast_height) > 0.25 * c.ballast_height)
    fail("ballast.height = " + io::format_number(c.ballast_height),
         "the sample's surface is at " + io::format_number(surface) + " m: a sample of another height");
  double r_max = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) r_max = std::max(r_max, w.discs.radius[i]);
  plate_width_ = c.plate_width > 0.0 ? c.plate_width : width_ - 0.02;
  if (plate_width_ > width_)
    fail("load.plate_width = " + io::format_number(plate_width_), "wider than the box (" + io::format_number(width_) + " m)");
  if (plate_width_ < 4.0 * r_max)
    fail("load.plate_width = " + io::format_number(plate_width_), "narrower than two of the largest discs (" + io::format_number(4.0 * r_max) + " m)");

  // Placement: the box base and the full-width probe plate go; the FE surface takes the base.
  // The plate carries the full load through a few grains: as stiff as the grains (the material's
  // kn, ks), not the box's soft side walls. The interface (ballast on the sub-ballast, a sand and
  // gravel layer much softer than the rock) takes the box walls' stiffness unless given.
  const double side_kn = w.walls[left].kn, side_ks = w.walls[left].ks;
  const double plate_kn = w.materials.front().kn, plate_ks = w.materials.front().ks;
  std::erase_if(w.walls, [](const dem::Wall& x) { return x.id == kBaseId || x.id == kPlateId; });
  const double side_top = surface + 0.5 * c.ballast_height;
  // The side walls are the TPSA's steel box: as stiff as the grains (the sample's soft box walls
  // let one grain at a wall overlap it by half its radius under the cyclic load).
  for (dem::Wall& x : w.walls) {
    // Down into the subgrade: as the FE surface settles, no gap opens under a side wall's end for
    // a grain to be squeezed into (the servo pushes the walls inward).
    if (x.id == kLeftId) x.p1 = {0.0, side_top}, x.p2 = {0.0, -c.subgrade_depth};
    if (x.id == kRightId) x.p1 = {width_, -c.subgrade_depth}, x.p2 = {width_, side_top};
    if (x.id == kLeftId || x.id == kRightId) {
      x.kn = plate_kn;
      x.ks = plate_ks;
    }
  }
  const int nx = c.nx > 0 ? c.nx : std::max(4, static_cast<int>(std::lround(width_ / 0.025)));
  fem::Mesh mesh = fem::rectangle(width_, c.subgrade_depth, nx, c.ny);
  for (double& y : mesh.y) y -= c.subgrade_depth;  // the FE surface at y = 0, the sample's base
  fe_ = std::make_unique<fem::Model>(std::move(mesh), c.soil);
  fe_->set_edges(fem::EdgeBc::RollerViscous, fem::EdgeBc::RollerViscous, fem::EdgeBc::Fixed, fem::EdgeBc::Free);
  fe_->set_gravity(w.settings.gravity.x, w.settings.gravity.y);
  left_ = wall_index(w, kLeftId, c.sample);
  right_ = wall_index(w, kRightId, c.sample);
  iface_ = std::make_unique<coupled::Interface>(w, *fe_, c.interface_kn > 0.0 ? c.interface_kn : side_kn,
                                                c.interface_ks > 0.0 ? c.interface_ks : side_ks, c.interface_friction);
  // The plate (sleeper), centred, just above the highest disc under it.
  const double x0 = 0.5 * (width_ - plate_width_), x1 = x0 + plate_width_;
  double top = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i)
    if (w.discs.x[i] + w.discs.radius[i] > x0 && w.discs.x[i] - w.discs.radius[i] < x1) top = std::max(top, w.discs.y[i] + w.discs.radius[i]);
  std::int64_t next_id = 1;
  for (const dem::Wall& x : w.walls) next_id = std::max(next_id, x.id + 1);
  dem::Wall plate;
  plate.id = next_id;
  plate.p1 = {x0, top + 1e-4};
  plate.p2 = {x1, top + 1e-4};
  plate.kn = plate_kn;
  plate.ks = plate_ks;
  plate.friction = c.interface_friction;
  plate_ = w.walls.size();
  w.walls.push_back(plate);
  for (int nd : fe_->mesh().top)
    if (fe_->x(nd) >= x0 - 1e-12 && fe_->x(nd) <= x1 + 1e-12) plate_nodes_.push_back(nd);

  // Servos: the plate (index 0), then the left and right walls at the confinement over the
  // ballast height (from the FE surface to the plate).
  const std::int64_t base_id = w.walls[iface_->walls().front()].id;
  auto servo = [&](std::int64_t id, dem::Vec2 dir, double stress, bool span) {
    dem::Servo s;
    s.wall_id = id;
    s.mode = dem::Servo::Mode::Stress;
    s.direction = dir;
    s.stress = stress;
    s.gain = c.servo_gain;
    s.max_speed = 0.5;
    if (span) {
      s.span_a_id = base_id;
      s.span_b_id = plate.id;
    }
    w.servos.push_back(s);
  };
  servo(plate.id, {0.0, -1.0}, c.stress_min, false);
  servo(kLeftId, {1.0, 0.0}, c.confinement, true);
  servo(kRightId, {-1.0, 0.0}, c.confinement, true);
  // The domain (dem::Domain): a grain flung out of the open box (over a side wall's top: the
  // plate can pump a free fragment that reached its top through the gap at its end) falls outside
  // the walls past the FE base and is retired there, instead of falling for ever. Generous across
  // and above, so that only a grain that has left the box is lost.
  w.settings.domain.xlo = -0.5 * width_;
  w.settings.domain.xhi = 1.5 * width_;
  w.settings.domain.ylo = -c.subgrade_depth - 2.0 * r_max;
  w.settings.domain.yhi = side_top + width_;

  // The step: 1 / (f steps_per_cycle), with DEM mass scaling where it exceeds the stable step.
  dt_ = 1.0 / (c.frequency * static_cast<double>(c.steps_per_cycle));
  if (c.actuator == "force") {
    // The plate's own explicit update, m dv = (F - push) dt, on the discs' contact springs: an
    // oscillator on a rigid base is stable when m > k dt^2 / 4; on discs that move too, Gershgorin's
    // bound on the plate's row asks m > k dt^2 / 2. k: at most every smallest disc that fits under
    // the plate touching it (conservative; the contact dashpots, if any, lower the bound further).
    double r_min = 1e300;
    for (std::size_t i = 0; i < w.discs.size(); ++i) r_min = std::min(r_min, w.discs.radius[i]);
    const double k_plate = plate_kn * plate_width_ / (2.0 * r_min);
    const double m_min = k_plate * dt_ * dt_ / 2.0;
    if (c.plate_mass < m_min)
      fail("load.plate_mass = " + io::format_number(c.plate_mass),
           "below the plate's stable minimum " + io::format_number(m_min) + " kg/m at dt = " + io::format_number(dt_) +
               " s (k dt^2 / 2, k: a row of the smallest discs under the plate)");
  }
  // With mass scaling World re-derives the inertial masses at every neighbour rebuild (a grain that
  // gains contacts, or meets the stiff box walls, stays stable) and the step stays dt_.
  w.settings.dt = dt_;
  w.settings.mass_scaling = c.mass_scaling;
  w.settings.mass_scaling_fixed = c.mass_scaling_fixed;
  w.settings.mass_scaling_dt = c.mass_scaling ? dt_ : 0.0;
  w.settings.dt_safety = c.dt_safety;
  w.settings.track_energy = true;
  w.settings.profile = true;  // run.json profile_s: where the step's time goes
  if (c.skin > 0.0) w.settings.skin = c.skin;
  w.settings.adaptive_skin = c.adaptive_skin;
  if (threads > 0) w.settings.threads = threads;
  else if (c.threads > 0) w.settings.threads = c.threads;
  w.settings.local_damping = c.settle_damping;
  try {
    w.initialize();
  } catch (const std::invalid_argument& e) {
    throw io::InputError(c.sample + ": " + e.what());
  }
  fe_->set_threads(w.threads());  // the run's thread count, as the DEM resolved it
  if (!c.mass_scaling && dt_ > w.dt_estimate())
    fail("numerics.steps_per_cycle = " + std::to_string(c.steps_per_cycle),
         "dt = " + io::format_number(dt_) + " s exceeds the DEM stable step " + io::format_number(w.dt_estimate()) +
             " s; raise it to at least " + std::to_string(static_cast<long long>(std::ceil(1.0 / (c.frequency * w.dt_estimate())))) +
             " or set numerics.mass_scaling = true");
  double m_true = 0.0, m_in = 0.0;
  for (std::size_t i = 0; i < w.discs.size(); ++i) {
    if (w.discs.fixed[i]) continue;
    m_true += w.discs.mass[i];
    m_in += 1.0 / w.discs.inv_mass[i];
  }
  mass_scale_ = m_true > 0.0 ? m_in / m_true : 1.0;
  const double fe_dt = fe_->stable_dt();
  // FE subcycling (coupled/interface.hpp) helps only where interior elements limit the FE step:
  // the interface nodes see the DEM forces held over the whole DEM step, which is stable only if
  // they are stable at that step with the contact stiffness they carry (numerics.md 6). So the
  // automatic choice is one FE step per DEM step, and a DEM step above the FE's stable step is
  // refused; fe_subcycles > 1 is for meshes refined inside, checked below at the interface nodes.
  subcycles_ = c.fe_subcycles > 0 ? c.fe_subcycles : 1;
  if (c.fe_subcycles == 0 && dt_ > fe_dt)
    fail("numerics.steps_per_cycle = " + std::to_string(c.steps_per_cycle),
         "dt = " + io::format_number(dt_) + " s exceeds the FE stable step " + io::format_number(fe_dt) +
             " s (with the interface contact stiffness); raise steps_per_cycle to at least " +
             std::to_string(static_cast<long long>(std::ceil(1.0 / (c.frequency * fe_dt)))) +
             ", lower subgrade.interface_kn, or coarsen the mesh");
  if (dt_ / subcycles_ > fe_->stable_dt(1.0))
    fail("numerics.fe_subcycles = " + std::to_string(c.fe_subcycles),
         "dt / fe_subcycles = " + io::format_number(dt_ / subcycles_) + " s exceeds the FE stable step " +
             io::format_number(fe_->stable_dt(1.0)) + " s");
  // The FE nodes see the DEM forces of the last pass held over the whole DEM step: stable only if
  // each interface node, with the contact stiffness it carries, is not faster than the step
  // (numerics.md 6: m_node >= (dt / 2)^2 (k_FE + k_c)); its FE stiffness is counted through the
  // FE stable step of the node itself, (2 / dt_FE)^2 m.
  {
    double worst = 1e300;
    const double k_c = 2.0 * std::max(c.interface_kn > 0.0 ? c.interface_kn : side_kn, c.interface_ks > 0.0 ? c.interface_ks : side_ks);
    for (int nd : fe_->mesh().top) {
      const double mn = fe_->mass()[static_cast<std::size_t>(nd)];
      worst = std::min(worst, 2.0 * std::sqrt(mn / k_c));
    }
    if (dt_ > 0.9 * worst)
      fail("numerics.steps_per_cycle = " + std::to_string(c.steps_per_cycle),
           "dt = " + io::format_number(dt_) + " s is too long for the lagged DEM-FE transfer: the interface nodes with the contact "
           "stiffness " + io::format_number(k_c) + " N/m need dt < " + io::format_number(0.9 * worst) +
           " s; raise steps_per_cycle or lower subgrade.interface_kn");
  }
  iface_->set_subcycles(subcycles_);
  iface_->set_step(dt_, c.settle_damping);
  surface_uy0.assign(plate_nodes_.size(), 0.0);
}

std::int64_t TpsaModel::plate_id() const { return w_->walls[plate_].id; }

double TpsaModel::plate_settlement() const { return w_->servos[0].displacement - ref.plate_displacement; }

double TpsaModel::subgrade_settlement() const {
  double s = 0.0;
  for (std::size_t k = 0; k < plate_nodes_.size(); ++k) s -= fe_->uy()[static_cast<std::size_t>(plate_nodes_[k])] - surface_uy0[k];
  return plate_nodes_.empty() ? 0.0 : s / static_cast<double>(plate_nodes_.size());
}

double TpsaModel::plate_stress() const { return w_->servos[0].measured; }

double TpsaModel::box_width() const { return w_->walls[right_].p1.x - w_->walls[left_].p1.x; }

TpsaModel::ElementArea TpsaModel::min_element_area() const {
  ElementArea worst;
  const fem::Mesh& mesh = fe_->mesh();
  for (std::size_t e = 0; e < fe_->elements(); ++e) {
    const auto& q = mesh.elements[e];
    double a = 0.0, a0 = 0.0, xc = 0.0, yc = 0.0;
    for (std::size_t k = 0; k < q.size(); ++k) {
      const int i = q[k], j = q[(k + 1) % q.size()];
      a += fe_->x(i) * fe_->y(j) - fe_->x(j) * fe_->y(i);
      a0 += mesh.x[static_cast<std::size_t>(i)] * mesh.y[static_cast<std::size_t>(j)] -
            mesh.x[static_cast<std::size_t>(j)] * mesh.y[static_cast<std::size_t>(i)];
      xc += fe_->x(i) / static_cast<double>(q.size());
      yc += fe_->y(i) / static_cast<double>(q.size());
    }
    const double r = a0 != 0.0 ? a / a0 : 1.0;
    if (r < worst.ratio) worst = {r, xc, yc};
  }
  return worst;
}

double TpsaModel::plate_x0() const { return std::min(w_->walls[plate_].p1.x, w_->walls[plate_].p2.x); }

double TpsaModel::rms_speed() const {
  const dem::Discs& d = w_->discs;
  double v2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d.fixed[i] == dem::kLostDisc) continue;  // out of the model, at rest
    v2 += d.vx[i] * d.vx[i] + d.vy[i] * d.vy[i];
    ++n;
  }
  return n ? std::sqrt(v2 / static_cast<double>(n)) : 0.0;
}

void TpsaModel::take_reference() {
  ref.time = w_->time();
  ref.plate_displacement = w_->servos[0].displacement;
  double surf = 0.0;
  for (std::size_t k = 0; k < plate_nodes_.size(); ++k) {
    surface_uy0[k] = fe_->uy()[static_cast<std::size_t>(plate_nodes_[k])];
    surf += fe_->y(plate_nodes_[k]);
  }
  surf /= static_cast<double>(std::max<std::size_t>(1, plate_nodes_.size()));
  ref.ballast_height = w_->walls[plate_].p1.y - surf;
  ref.bonds_intact = static_cast<std::int64_t>(w_->bonds.intact());
  ref.bonds_lost = static_cast<std::int64_t>(w_->bonds.count(dem::BondBreak::Lost));
  ref.box_width = box_width();
  const dem::EnergyLedger e = w_->energy();
  ref.gravity_work = e.gravity_work;
  ref.boundary_work = e.boundary_work;
  ref.interface_work = iface_->work_on_discs();
  fe_->reset_energy();  // the FE ledger counts from here
  ref.coupled_balance = coupled_energy().balance;
}

TpsaModel::CoupledEnergy TpsaModel::coupled_energy() const {
  const dem::EnergyLedger e = w_->energy();
  const fem::EnergyLedger f = fe_->energy();
  const double wi = iface_->work_on_discs();
  CoupledEnergy c;
  c.balance = e.balance() + wi + f.balance() + f.external_work;
  c.input = (e.gravity_work - ref.gravity_work) + (e.boundary_work - wi - (ref.boundary_work - ref.interface_work)) +
            f.gravity_work + f.reaction_work;
  return c;
}

void TpsaModel::settle_settings(const TrackConfig& c) {
  dem::Servo& p = w_->servos[0];
  p.mode = dem::Servo::Mode::Stress;
  p.stress = c.stress_min;
  for (std::size_t k = 1; k < w_->servos.size(); ++k) {
    w_->servos[k].slow_speed = 0.0;
    w_->servos[k].max_speed = 0.5;
  }
  w_->settings.local_damping = c.settle_damping;
  iface_->set_step(dt_, c.settle_damping);
}

void TpsaModel::cyclic_settings(const TrackConfig& c) {
  dem::Servo& p = w_->servos[0];
  p.mode = c.actuator == "force" ? dem::Servo::Mode::ForceHaversine : dem::Servo::Mode::Haversine;
  p.mass = c.plate_mass;
  p.stress_min = c.stress_min;
  p.stress_max = c.stress_max;
  p.frequency = c.frequency;
  p.cycles = 0.0;
  p.t0 = ref.time;
  for (std::size_t k = 1; k < w_->servos.size(); ++k) {
    w_->servos[k].slow_speed = c.sides == "held" ? 0.0 : c.confinement_speed;
    w_->servos[k].average_time = 1.0 / c.frequency;
    // Held: a servo that may not move is a fixed wall that still measures its stress.
    w_->servos[k].max_speed = c.sides == "held" ? 0.0 : 0.5;
  }
  w_->settings.local_damping = c.local_damping;
  iface_->set_step(dt_, c.fe_damping);
}

namespace {
template <class IO, class Ref>
void ref_io(IO& io, Ref& r) {
  io.pod(r.time);
  io.pod(r.plate_displacement);
  io.pod(r.ballast_height);
  io.pod(r.bonds_intact);
  io.pod(r.bonds_lost);
  io.pod(r.gravity_work);
  io.pod(r.boundary_work);
  io.pod(r.interface_work);
  io.pod(r.coupled_balance);
  io.pod(r.box_width);
}
}  // namespace

void TpsaModel::save(std::ostream& o) {
  w_->save(o);
  fe_->save(o);
  io::BinaryWriter b{o};
  iface_->state_io(b);
  ref_io(b, ref);
  b.same(surface_uy0, "interface node");
}

void TpsaModel::load(std::istream& in) {
  w_->load(in);
  fe_->load(in);
  io::BinaryReader b{in};
  iface_->state_io(b);
  ref_io(b, ref);
  b.same(surface_uy0, "interface node");
}

}  // namespace ts::sim
