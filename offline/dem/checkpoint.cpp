// World::save / World::load: every member that evolves during a run, listed once (state_io) for
// both directions. Derived tables that initialize() rebuilds from the scene (contact parameter
// tables, material data) are not written; the neighbour lists and their per-pair history are,
// so the resumed run needs no rebuild and follows the same arithmetic as the uninterrupted one.
#include "common/checkpoint.hpp"
#include "dem/world.hpp"

namespace ts::dem {

template <class Self, class IO>
void World::state_io(Self& w, IO& io) {
  auto& d = w.discs;
  for (auto* v : {&d.x, &d.y, &d.vx, &d.vy, &d.omega, &d.theta, &d.fx, &d.fy, &d.moment, &d.radius, &d.mass, &d.inertia,
                  &d.inv_mass, &d.inv_inertia, &d.x_build, &d.y_build, &d.skin_extra, &d.ext_fx, &d.ext_fy, &d.ext_m})
    io.same(*v, "disc");
  io.same(d.material, "disc");
  io.same(d.fixed, "disc");
  io.same(d.prescribed, "disc");
  io.same(d.clump, "disc");
  io.same(d.id, "disc");
  io.same(d.tag, "disc");
  io.same(d.grain, "disc");
  io.same(w.walls, "wall");
  for (auto* v : {&w.bonds.fn, &w.bonds.fs, &w.bonds.moment}) io.same(*v, "bond");
  io.same(w.bonds.state, "bond");
  auto& c = w.clumps;
  for (auto* v : {&c.x, &c.y, &c.theta, &c.vx, &c.vy, &c.omega, &c.fx, &c.fy, &c.moment, &c.rx, &c.ry, &c.ext_fx, &c.ext_fy,
                  &c.ext_m})
    io.vec(*v);
  for (auto& s : w.servos) {
    io.pod(s.velocity);
    io.pod(s.displacement);
    io.pod(s.measured);
    io.pod(s.measured_mean);
    io.pod(s.target);
  }
  io.vec(w.bond_events);
  io.vec(w.lost);
  io.vec(w.pairs_.row_start);
  io.vec(w.pairs_.j);
  io.vec(w.pairs_.image);
  io.vec(w.wall_pairs_.row_start);
  io.vec(w.wall_pairs_.wall);
  io.vec(w.pair_i_);
  for (auto& v : w.pair_hist_) io.vec(v);
  for (auto* v : {&w.pair_ov_, &w.out_fx_, &w.out_fy_, &w.out_mi_, &w.out_mj_}) io.vec(*v);
  io.vec(w.rev_start_);
  io.vec(w.rev_pair_);
  io.vec(w.wall_disc_);
  for (auto& v : w.wall_hist_) io.vec(v);
  for (auto* v : {&w.wfx_, &w.wfy_, &w.wmd_, &w.wcx_, &w.wcy_, &w.wxi_, &w.wov_, &w.wpow_})
    io.vec(*v);
  io.vec(w.wactive_);
  io.vec(w.built_wall_ids_);
  io.vec(w.bond_ia_);
  io.vec(w.bond_ib_);
  for (auto* v : {&w.bfx_, &w.bfy_, &w.bma_, &w.bmb_}) io.vec(*v);
  io.vec(w.bond_row_);
  io.vec(w.bond_entry_);
  io.vec(w.bond_flag_);
  io.vec(w.index_of_tag_);
  for (auto* v : {&w.dt_, &w.dt_estimate_, &w.skin_, &w.max_damping_ratio_, &w.time_, &w.time_base_, &w.wall_power_, &w.max_disp_,
                  &w.max_wall_disp_})
    io.pod(*v);
  for (auto* v : {&w.step_base_, &w.step_, &w.rebuilds_}) io.pod(*v);
  io.pod(w.first_kick_);
  io.pod(w.optional_);
  io.pod(w.contacts_);
  io.pod(w.wall_contacts_);
  io.pod(w.ledger_);
}

void World::save(std::ostream& o) const {
  io::BinaryWriter w{o};
  state_io(*this, w);
  if (!o) throw std::runtime_error("checkpoint: write failed");
}

void World::load(std::istream& in) {
  if (!initialized_) throw std::runtime_error("checkpoint: load into an initialized world of the same scene");
  io::BinaryReader r{in};
  state_io(*this, r);
  // Derived in each force pass (surface_winners), sized as the lists.
  wwin_.assign(wall_pairs_.size(), 0);
  // Not in the checkpoint: set again by the next build (PairTopology::beyond).
  pairs_.beyond.clear();
  wall_pairs_.beyond.clear();
  index_grown();
}

}  // namespace ts::dem
