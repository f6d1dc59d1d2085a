// The DEM world: owns discs, walls, materials and contacts, and advances them in time.
//
// One step (leapfrog, equivalent to velocity Verlet; PFC2D cycle):
//   1. integrate  v^{n+1/2} = v^{n-1/2} + dt (F^n + F_damp^n)/m,  x^{n+1} = x^n + dt v^{n+1/2}
//      (the very first step is a half kick from the given v^0, so trajectories under constant
//      force are exact);
//   2. rebuild the Verlet list when 2 max(|x - x_build| - skin_extra) (+ wall motion) exceeds
//      the skin (skin_extra: a disc's own extra reach, SolverSettings::adaptive_skin);
//   3. contact forces F^{n+1} from positions x^{n+1} and velocities v^{n+1/2}.
// So between steps positions and forces are synchronous; velocities are half a step behind and
// sync_velocity() gives the synchronous value.
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/bonds.hpp"
#include "dem/clumps.hpp"
#include "dem/discs.hpp"
#include "dem/fix.hpp"
#include "dem/loads.hpp"
#include "dem/material.hpp"
#include "dem/neighbor.hpp"
#include "dem/periodic.hpp"
#include "dem/servo.hpp"
#include "dem/vec2.hpp"
#include "dem/walls.hpp"

namespace ts::dem {

inline constexpr std::size_t kAutoThreadsMinDiscs = 2000;

// Where the discs may be (m). A free disc whose centre leaves it is lost: at a neighbour rebuild
// it is retired where it is (Discs::fixed = kLostDisc: at rest, in no contact, its intact bonds
// BondBreak::Lost), its kinetic and stored energy booked as EnergyLedger::lost and the
// retirement listed in World::lost. It goes with the leaving discs it touches or is bonded to,
// once none of them touches a wall or a disc inside, or is bonded to one (world_domain.cpp). So one grain flung out of an open box (over a wall's top, past
// its end) does not fall for ever, stretching the neighbour grid and forcing a rebuild every step
// (LAMMPS deletes such "lost atoms" with thermo_modify lost ignore, PFC with its domain's
// "destroy" condition). Unbounded by default; fixed, driven and clump-member discs are never
// retired (so neither are clumped grains), and a periodic dimension is not bounded by it.
struct Domain {
  double xlo = -std::numeric_limits<double>::infinity(), xhi = std::numeric_limits<double>::infinity();
  double ylo = -std::numeric_limits<double>::infinity(), yhi = std::numeric_limits<double>::infinity();
  bool bounded() const { return std::isfinite(xlo) || std::isfinite(xhi) || std::isfinite(ylo) || std::isfinite(yhi); }
  bool contains(double x, double y) const { return x >= xlo && x <= xhi && y >= ylo && y <= yhi; }
};

// A disc retired by the domain.
struct LostDisc {
  std::int64_t step = 0;
  double time = 0.0;
  std::int64_t id = 0, grain = -1;  // user id, grain id
  std::int64_t tag = 0;              // creation index (64 bits: no padding in the checkpoint)
  double x = 0.0, y = 0.0, vx = 0.0, vy = 0.0, radius = 0.0;
  double energy = 0.0;       // kinetic and stored energy it took (J per metre)
  std::int64_t bonds = 0;    // intact bonds retired with it
};
inline constexpr std::size_t kBuiltinFixes = 2;  // loads, servos (World::fixes())

struct SolverSettings {
  double dt = 0.0;           // s; 0 = automatic (critical-step estimate times dt_safety)
  double dt_safety = 0.8;    // PFC default safety factor
  Vec2 gravity{0.0, 0.0};
  double local_damping = 0.0;  // PFC local non-viscous damping coefficient alpha
  StiffnessMode stiffness_mode = StiffnessMode::Contact;
  double skin = 0.0;           // m; 0 = automatic (0.25 x the smallest radius)
  // Per-disc extra reach (Discs::skin_extra), up to this many skins (0 = off): at each rebuild a
  // disc gets the reach its displacement over the last interval asks for the time in which the
  // bulk (the 90th percentile of the discs' displacements) moves half the skin, times 1.5, so a
  // few fast discs (fragments rattling in a pore) no longer set the rebuild rate for all. Each
  // pair is listed to a gap of skin + both extras, and a disc may move half the skin plus its
  // extra: no contact is missed. Mass scaling counts only the pairs within the skin, but the
  // masses are re-derived at rebuilds, so fewer rebuilds still change them (offline/dem/README.md).
  // In a periodic cell no searched radius exceeds what the cell's minimum image allows, and a
  // periodic cell with walls gets no extras.
  double adaptive_skin = 0.0;
  // Density scaling for quasi-static runs only: inertial masses are raised so that the
  // automatic step equals mass_scaling_dt. It changes the dynamics (natural frequencies drop),
  // so never use it for wave, impact or cyclic-inertia studies. Gravity keeps the true mass.
  bool mass_scaling = false;
  double mass_scaling_dt = 0.0;
  // false: the inertial masses are re-derived at every neighbour rebuild from the pairs then
  // listed (a disc that gains contacts stays stable; the inertia then depends on the skin and
  // changes without work). true: derived once, at initialize / reconfigure, from a conservative
  // stiffness (the listed pairs and bonds, but at least 6 of the stiffest contact the disc's
  // material can meet) and kept.
  bool mass_scaling_fixed = false;
  double max_overlap_ratio = 0.5;  // blow-up when overlap > ratio x the smaller radius
  bool track_energy = true;
  int reorder_every = 16;  // neighbour rebuilds between Morton reorderings (0 = never)
  int min_coordination = 4;  // contacts assumed per disc in the automatic step estimate
  // OpenMP threads for this world; 0 = automatic: 1 below kAutoThreadsMinDiscs discs, else
  // OMP_NUM_THREADS (or the OpenMP default).
  int threads = 0;
  // Time the phases of each step into World::profile (thread 0's view: a phase's wall time, load
  // imbalance included in the phase that waits). Off by default; two clock reads per phase.
  bool profile = false;
  Domain domain;  // a free disc leaving it is retired (Domain)
};

// Where a step's time goes (seconds, accumulated while SolverSettings::profile is on).
struct StepProfile {
  double fixes = 0.0;      // before_step and after_forces fixes (servos, the DEM-FE interface)
  double integrate = 0.0;  // velocity and position update, finite check
  double rebuild = 0.0;    // neighbour lists (when a disc moved half the skin) and reordering
  double pairs = 0.0;      // disc-disc contact forces
  double walls = 0.0;      // disc-wall contact forces
  double bonds = 0.0;      // parallel bonds
  double reduce = 0.0;     // summing the forces per disc
  double finish = 0.0;     // bond-break events, wall resultants, ledger totals
  std::int64_t steps = 0;
  double total() const { return fixes + integrate + rebuild + pairs + walls + bonds + reduce + finish; }
};

// Laps of a steady clock into StepProfile fields; does nothing when off.
class ProfileClock {
 public:
  explicit ProfileClock(bool on) : on_(on) {
    if (on_) last_ = std::chrono::steady_clock::now();
  }
  void lap(double& into) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    into += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  bool on_;
  std::chrono::steady_clock::time_point last_{};
};

// Energy ledger (Woo EnergyTracker style). Stored energies are evaluated at the current step;
// dissipations and works are accumulated from t = 0. balance() closes to O(dt) boundary terms.
struct EnergyLedger {
  double kinetic = 0.0;                // translational + rotational, synchronous velocities
  double strain = 0.0;                 // contact springs: Fn^2/(2kn) + Fs^2/(2ks) + Mr^2/(2kr)
  double friction = 0.0;               // Coulomb slip dissipation
  double rolling = 0.0;                // rolling-resistance dissipation (contact_rolling.hpp)
  double viscous = 0.0;                // dashpot dissipation
  double local_damping = 0.0;          // local non-viscous damping dissipation
  double gravity_work = 0.0;           // work done by gravity
  double boundary_work = 0.0;          // work done by walls and prescribed (fixed) discs
  double bond_strain = 0.0;            // parallel bonds: Fn^2/(2 kn A) + Fs^2/(2 ks A) + M^2/(2 kn I)
  double bond_break = 0.0;             // bond strain energy released when bonds broke
  // Kinetic energy that re-deriving the scaled inertial masses at a rebuild adds (mass scaling
  // that follows the contacts: 1/2 (m' - m) v^2 at the velocities then held, plus the synchronous
  // velocity's dt^2/8 F^2 (1/m' - 1/m); the same for I and w); a numerical input, booked so that
  // the ledger still closes and its size is seen.
  double mass_change = 0.0;
  // Kinetic and stored energy (its contacts' and intact bonds' springs) carried out of the world
  // by discs retired where they left the domain (SolverSettings::domain).
  double lost = 0.0;
  double initial = 0.0;                // kinetic + strain + bond strain at t = 0
  double balance() const {
    return kinetic + strain + bond_strain + friction + rolling + viscous + local_damping + bond_break + lost -
           gravity_work - boundary_work - mass_change - initial;
  }
  double scale() const;  // magnitude used to judge balance()
};

// Raised when the simulation goes unstable: names the body and suggests the cause.
class BlowUp : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ContactView {
  std::int64_t i = 0, j = 0;  // user ids (j = wall id for wall contacts)
  bool wall = false;
  double fn = 0.0, fs = 0.0;  // elastic normal and shear force (N), as the contact law computed them
  double fx = 0.0, fy = 0.0;  // total contact force on the second body (the disc, for walls)
  double cx = 0.0, cy = 0.0;  // contact point
  double xi = 0.0, yi = 0.0, xj = 0.0, yj = 0.0;  // centres (j: contact point for walls)
};

class World {
 public:
  std::vector<Material> materials;
  Discs discs;
  std::vector<Wall> walls;
  Bonds bonds;
  Clumps clumps;
  std::vector<Servo> servos;  // wall controllers, updated at the start of every step
  std::vector<BodyLoad> loads;        // external loads from time functions (before every step)
  std::vector<VelocityDrive> drives;  // prescribed velocities per degree of freedom
  // Fixes called at the step's hooks (dem/fix.hpp); the first two are the built-in loads and
  // servos, then user fixes in the order added.
  void add_fix(FixPtr f);
  // Removes the user fix of that name; false when there is none.
  bool remove_fix(const std::string& name);
  const std::vector<FixPtr>& fixes() const { return fixes_; }
  SolverSettings settings;
  PeriodicCell cell;
  // Every bond break so far, in order (step, then bond index).
  std::vector<BondEvent> bond_events;
  // Every disc retired by the domain so far, in order (step, then tag).
  std::vector<LostDisc> lost;
  StepProfile profile;  // filled while settings.profile is on

  // Call once after setup: derives contact parameters, the time step and the first contact
  // forces. Throws std::invalid_argument for an unusable set-up.
  void initialize();
  // After changing settings, materials, walls or adding bodies mid-run (a new stage): re-derives
  // what initialize derives but keeps time, step, contact history (keyed by disc tags and wall
  // ids) and the energy ledger; the energy the change adds is booked as boundary work.
  void reconfigure();
  void step();
  void run(std::int64_t steps) {
    for (std::int64_t k = 0; k < steps; ++k) step();
  }

  double dt() const { return dt_; }
  double dt_estimate() const { return dt_estimate_; }  // stable-step estimate (no safety)
  std::int64_t step_index() const { return step_; }
  double time() const { return time_; }
  std::int64_t rebuilds() const { return rebuilds_; }
  double skin() const { return skin_; }
  int threads() const { return threads_; }
  std::size_t pair_list_size() const { return pairs_.size(); }
  std::size_t active_contacts() const { return contacts_; }
  std::size_t active_wall_contacts() const { return wall_contacts_; }

  EnergyLedger energy() const;
  // Synchronous (whole-step) velocity of disc i; for a clump member the rigid-body velocity of
  // its clump's synchronous motion at the member's centre.
  void sync_velocity(std::size_t i, double& vx, double& vy, double& w) const;
  // Synchronous velocity and spin of clump c.
  void clump_sync_velocity(std::size_t c, double& vx, double& vy, double& w) const;
  std::size_t index_of_tag(std::int32_t tag) const {
    return static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(tag)]);
  }
  std::vector<ContactView> contacts() const;
  // Intact parallel bonds as contacts: force of the bond on disc b (second body) and the
  // bond's contact point.
  std::vector<ContactView> bond_contacts() const;

  // FE coupling: moves a wall's end points and sets their velocities (call between steps).
  void set_wall_nodes(std::size_t w, Vec2 p1, Vec2 p2, Vec2 v1, Vec2 v2);
  // Recomputes forces at the current positions (after an external change of state). The
  // contact and bond springs take no increment: nothing has moved through a step.
  void refresh_forces() { compute_forces(); }

  // Checkpoint of the whole evolving state (discs in their current order, walls, bonds,
  // clumps, servo state, neighbour lists with their contact history, time, step, energy
  // ledger), binary. load() needs a world initialized from the same scene; a resumed run then
  // continues bit for bit as the uninterrupted one. Throws std::runtime_error on a mismatch.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  struct alignas(64) ThreadAcc {
    double friction = 0.0, viscous = 0.0, wall_power = 0.0, max_overlap = 0.0, rolling = 0.0;
    double local = 0.0, gravity = 0.0, boundary = 0.0, max_disp2 = 0.0;
    double bond_break = 0.0;
    std::int64_t contacts = 0, wall_contacts = 0;
    bool bad = false;
    std::vector<std::int32_t> broken;  // bonds broken in this thread's share this step
  };

  void setup();
  void derive_parameters();
  void estimate_dt(bool first);
  bool needs_rebuild() const;
  void rebuild();
  void retire_lost();  // at a rebuild: free discs outside settings.domain (world_domain.cpp)
  // Stored energy at the last force pass (J/m) of pair entry p of disc i (0 when apart), of wall
  // entry q of disc i (0 when not in touch) and of bond b (its springs; World::energy, retire_lost).
  double pair_energy(std::size_t i, std::size_t p) const;
  double wall_energy(std::size_t i, std::size_t q) const;
  double bond_energy(std::size_t b) const;
  // Outside settings.domain in a non-periodic dimension (a periodic one wraps, it is not bounded).
  bool outside_domain(double x, double y) const {
    const Domain& d = settings.domain;
    return (!cell.px && (x < d.xlo || x > d.xhi)) || (!cell.py && (y < d.ylo || y > d.yhi));
  }
  void reorder();
  void compute_forces();  // force pass between steps: springs take no increment
  // clock: thread 0's, to time the phases (null: not timed).
  void force_part(std::size_t t, std::size_t T, ProfileClock* clock = nullptr);
  void gather_forces(std::size_t begin, std::size_t end);  // the discs' totals from the kernels' outputs
  void finish_forces();
  void integrate_part(std::size_t t, std::size_t T);
  bool finish_integrate();
  void setup_clumps();
  void integrate_clumps(double& local, double& gravity, double& boundary, double& max_d2);
  void clump_resultant(std::size_t c, double& Fx, double& Fy, double& M) const;
  void clump_external(std::size_t c, double& Fx, double& Fy, double& M) const;
  void place_members(std::size_t c);
  // Opt: the optional sub-models of the contact law in use (ContactLaw::kDamped, kRolls).
  template <bool Periodic, bool Energy, bool SingleMaterial, unsigned Opt>
  void pair_forces(std::size_t begin, std::size_t end, ThreadAcc& acc);
  // Surfaces: some wall is part of a surface (Wall::surface); without, the kernel is the per-wall
  // one alone (the same arithmetic as before surfaces existed, so runs without them are unchanged).
  template <bool Energy, unsigned Opt, bool Surfaces>
  void wall_forces(std::size_t begin, std::size_t end, ThreadAcc& acc);
  template <bool Energy>
  void bond_forces(std::size_t begin, std::size_t end, ThreadAcc& acc);
  void index_bonds();  // disc indices of bond ends and the per-disc bond lists
  void surface_winners(std::size_t i);  // disc i's one contact per wall surface (Wall::surface)
  template <bool Energy, bool First>
  void integrate_range(std::size_t begin, std::size_t end, ThreadAcc& acc);
  [[noreturn]] void report_blow_up() const;
  void set_threads(int threads);
  // The checkpointed members, in one list for save and load (checkpoint.cpp).
  template <class Self, class IO>
  static void state_io(Self& w, IO& io);
  const ContactParams& pair_params(std::size_t i, std::size_t j) const {
    return pair_table_[static_cast<std::size_t>(discs.material[i]) * materials.size() +
                       static_cast<std::size_t>(discs.material[j])];
  }
  const ContactParams& wall_params(std::size_t w, std::size_t i) const {
    return wall_table_[w * materials.size() + static_cast<std::size_t>(discs.material[i])];
  }
  double image_x(std::uint8_t code) const { return shift_x_[code]; }
  double image_y(std::uint8_t code) const { return shift_y_[code]; }
  static ContactLaw::History history_at(const std::array<std::vector<double>, ContactLaw::kHistory>& h,
                                        std::size_t e) {
    ContactLaw::History out;
    for (int q = 0; q < ContactLaw::kHistory; ++q) out[static_cast<std::size_t>(q)] = h[static_cast<std::size_t>(q)][e];
    return out;
  }

  NeighborSearch search_;
  PairTopology pairs_;
  WallTopology wall_pairs_;
  // Per-pair state, aligned with pairs_: first disc of the pair, the contact law's history
  // (ContactLaw::kHistory slots: shear spring force, last dashpot forces, rolling moment);
  // outputs: the overlap the kernel found (r_i + r_j - d, negative when apart), force on the
  // second disc and the moments on both.
  std::vector<std::int32_t> pair_i_;
  std::array<std::vector<double>, ContactLaw::kHistory> pair_hist_;
  std::vector<double> pair_ov_, out_fx_, out_fy_, out_mi_, out_mj_;
  // Pairs grouped by their second disc, for the gather (fixed order: deterministic sums).
  std::vector<std::int32_t> rev_start_, rev_pair_;
  // Per disc-wall entry: disc, the contact law's history, outputs (force on the wall, moment on
  // the disc, contact point, position along the wall, overlap, active flag).
  std::vector<std::int32_t> wall_disc_;
  std::array<std::vector<double>, ContactLaw::kHistory> wall_hist_;
  std::vector<double> wfx_, wfy_, wmd_, wcx_, wcy_, wxi_, wov_, wpow_;
  std::vector<std::uint8_t> wactive_;
  std::vector<std::uint8_t> wwin_;  // per entry: its surface's closest segment in touch (surface_winners)
  bool any_surface_ = false;        // some wall is part of a surface (Wall::surface > 0)
  std::vector<std::int64_t> built_wall_ids_;  // wall ids by index at the last build (history keys)
  // Contact history carried across a rebuild, bucketed by the lower disc tag (pairs) or by the
  // disc's tag (walls): a counting sort, then a scan of a few entries per new contact (rebuild).
  struct CarriedPair {
    std::int32_t lo, hi;  // tags
    ContactLaw::History h;
  };
  struct CarriedWall {
    std::int32_t tag;
    std::int64_t wall;  // id
    ContactLaw::History h;
  };
  std::vector<CarriedPair> carry_pairs_, carry_pairs_sorted_;
  std::vector<CarriedWall> carry_walls_, carry_walls_sorted_;
  std::vector<std::int32_t> carry_pair_start_, carry_wall_start_;
  // Bonds: current disc indices of both ends, per-bond outputs (force on B, moments on A and
  // B), and per-disc lists of (2 bond + side) entries for the gather.
  std::vector<std::int32_t> bond_ia_, bond_ib_;
  std::vector<double> bfx_, bfy_, bma_, bmb_;
  std::vector<std::int32_t> bond_row_, bond_entry_;
  std::vector<std::uint8_t> bond_flag_;  // broken in this pass
  // The bond kernel's byte arrays widened to int32 (as dof_code_): state at the pass's start, and
  // the mode (1 tension, 2 shear) of a bond breaking in the pass, 0 otherwise.
  std::vector<std::int32_t> bond_state32_, bond_break32_;
  std::vector<double> bond_tan_phi_;

  std::vector<ContactParams> pair_table_, wall_table_;
  std::vector<double> pair_columns_;  // pair_table_ as the pair kernel reads it (ContactLaw::to_columns)
  std::vector<std::int32_t> index_of_tag_;
  int threads_ = 1;
  std::vector<ThreadAcc> acc_;
  // fixed | prescribed << 8 per disc, widened at each step for the integration loop: GCC 12 does
  // not vectorize a loop that mixes byte loads with doubles ("no vectype"), it does with int32.
  std::vector<std::int32_t> dof_code_;
  double shift_x_[9] = {}, shift_y_[9] = {};

  // Time over which the force pass integrates the springs' increments (v dt): the step's dt in
  // World::step (the dt that moved the positions, before a rebuild may lower dt_), 0 for the
  // passes between steps (initialize, refresh_forces), so bonds and shear springs created
  // between moving discs start stress-free.
  double increment_dt_ = 0.0;
  double dt_ = 0.0, dt_estimate_ = 0.0, skin_ = 0.0, max_damping_ratio_ = 0.0;
  double time_ = 0.0;
  // Time is t_base + (step - step_base) dt, re-based when dt changes, so it does not drift
  // by accumulated round-off.
  double time_base_ = 0.0;
  std::int64_t step_base_ = 0;
  std::int64_t step_ = 0, rebuilds_ = 0;
  bool first_kick_ = true;
  bool any_prescribed_ = false;  // setup(): a fixed disc or a driven degree of freedom exists
  std::vector<FixPtr> fixes_ = builtin_fixes();
  static std::vector<FixPtr> builtin_fixes();
  bool initialized_ = false;
  unsigned optional_ = 0;  // optional contact sub-models some contact uses (ContactLaw::kDamped, kRolls)
  std::size_t setup_discs_ = 0, setup_clumps_ = 0, setup_bonds_ = 0;  // body counts at the last set-up
  std::size_t contacts_ = 0, wall_contacts_ = 0;
  double wall_power_ = 0.0;  // power delivered by walls to discs at the current step
  // max_disp_: the largest displacement since the build beyond a disc's skin_extra.
  double max_disp_ = 0.0, max_wall_disp_ = 0.0;
  // Discs with skin_extra > 0 (their displacement is checked in finish_integrate), and per disc
  // 1.0, or 0.0 for those (the integration loop's maximum leaves them out).
  std::vector<std::int32_t> grown_;
  std::vector<double> plain_;
  std::vector<double> scratch_disp_;
  void grow_skins();   // sets Discs::skin_extra before a build (SolverSettings::adaptive_skin)
  void index_grown();  // grown_ and plain_ from Discs::skin_extra
  std::vector<double> scratch_kt_, scratch_kr_;
  EnergyLedger ledger_;      // accumulated terms
};

}  // namespace ts::dem
