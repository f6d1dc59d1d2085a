// World::save / World::load: every member that evolves during a run, in declaration order.
// Derived tables that initialize() rebuilds from the scene (contact parameter tables, material
// data) are not written; the neighbour lists and their per-pair history are, so the resumed
// run needs no rebuild and follows the same arithmetic as the uninterrupted one.
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dem/world.hpp"

namespace ts::dem {
namespace {

constexpr char kMagic[8] = {'T', 'S', 'D', 'E', 'M', 'C', 'K', '1'};

struct Writer {
  std::ostream& o;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    o.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::uint64_t n = v.size();
    pod(n);
    if (n) o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  }
};

struct Reader {
  std::istream& in;
  template <class T>
  void pod(T& v) {
    in.read(reinterpret_cast<char*>(&v), sizeof v);
    if (!in) throw std::runtime_error("checkpoint: truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > (std::uint64_t{1} << 34) / sizeof(T)) throw std::runtime_error("checkpoint: corrupt array length");
    v.resize(static_cast<std::size_t>(n));
    if (n) in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in) throw std::runtime_error("checkpoint: truncated");
  }
  // An array whose length is fixed by the scene: a different length is another scene.
  template <class T>
  void same(std::vector<T>& v, const char* what) {
    const std::size_t before = v.size();
    vec(v);
    if (v.size() != before) throw std::runtime_error(std::string("checkpoint: ") + what + " count differs from this scene");
  }
};

template <class IO, class D>
void discs_io(IO& io, D& d) {
  for (auto* v : {&d.x, &d.y, &d.vx, &d.vy, &d.omega, &d.theta, &d.fx, &d.fy, &d.moment, &d.radius, &d.mass, &d.inertia,
                  &d.inv_mass, &d.inv_inertia, &d.x_build, &d.y_build, &d.ext_fx, &d.ext_fy, &d.ext_m})
    io.vec(*v);
  io.vec(d.material);
  io.vec(d.fixed);
  io.vec(d.clump);
  io.vec(d.id);
  io.vec(d.tag);
  io.vec(d.grain);
}

}  // namespace

void World::save(std::ostream& o) const {
  Writer w{o};
  o.write(kMagic, sizeof kMagic);
  const std::uint64_t counts[5] = {discs.size(), walls.size(), bonds.size(), clumps.size(), servos.size()};
  for (std::uint64_t c : counts) w.pod(c);
  discs_io(w, discs);
  w.vec(walls);
  for (auto* v : {&bonds.fn, &bonds.fs, &bonds.moment}) w.vec(*v);
  w.vec(bonds.state);
  for (auto* v : {&clumps.x, &clumps.y, &clumps.theta, &clumps.vx, &clumps.vy, &clumps.omega, &clumps.fx, &clumps.fy,
                  &clumps.moment, &clumps.rx, &clumps.ry})
    w.vec(*v);
  for (const Servo& s : servos) {
    w.pod(s.velocity);
    w.pod(s.displacement);
    w.pod(s.measured);
    w.pod(s.target);
  }
  w.vec(bond_events);
  w.vec(pairs_.row_start);
  w.vec(pairs_.j);
  w.vec(pairs_.image);
  w.vec(wall_pairs_.row_start);
  w.vec(wall_pairs_.wall);
  w.vec(pair_i_);
  for (auto* v : {&pair_fs_, &pair_fdn_, &pair_fds_, &out_fx_, &out_fy_, &out_mi_, &out_mj_}) w.vec(*v);
  w.vec(rev_start_);
  w.vec(rev_pair_);
  w.vec(wall_disc_);
  for (auto* v : {&wall_fs_, &wall_fdn_, &wall_fds_, &wfx_, &wfy_, &wmd_, &wcx_, &wcy_, &wxi_, &wov_, &wpow_}) w.vec(*v);
  w.vec(wactive_);
  w.vec(bond_ia_);
  w.vec(bond_ib_);
  for (auto* v : {&bfx_, &bfy_, &bma_, &bmb_}) w.vec(*v);
  w.vec(bond_row_);
  w.vec(bond_entry_);
  w.vec(bond_flag_);
  w.vec(index_of_tag_);
  for (double v : {dt_, dt_estimate_, skin_, max_damping_ratio_, time_, time_base_, wall_power_, max_disp_, max_wall_disp_})
    w.pod(v);
  for (std::int64_t v : {step_base_, step_, rebuilds_}) w.pod(v);
  const std::uint8_t flags = static_cast<std::uint8_t>((first_kick_ ? 1 : 0) | (any_dashpot_ ? 2 : 0));
  w.pod(flags);
  const std::uint64_t c2[2] = {contacts_, wall_contacts_};
  w.pod(c2);
  w.pod(ledger_);
  if (!o) throw std::runtime_error("checkpoint: write failed");
}

void World::load(std::istream& in) {
  if (!initialized_) throw std::runtime_error("checkpoint: load into an initialized world of the same scene");
  Reader r{in};
  char magic[8];
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof magic) != 0) throw std::runtime_error("checkpoint: not a tracksettle DEM checkpoint");
  std::uint64_t counts[5];
  for (std::uint64_t& c : counts) r.pod(c);
  if (counts[0] != discs.size() || counts[1] != walls.size() || counts[2] != bonds.size() || counts[3] != clumps.size() ||
      counts[4] != servos.size())
    throw std::runtime_error("checkpoint: written for a scene with other discs, walls, bonds, clumps or servos");
  discs_io(r, discs);
  if (discs.x.size() != counts[0]) throw std::runtime_error("checkpoint: disc arrays differ from this scene");
  r.same(walls, "wall");
  for (auto* v : {&bonds.fn, &bonds.fs, &bonds.moment}) r.same(*v, "bond");
  r.same(bonds.state, "bond");
  for (auto* v : {&clumps.x, &clumps.y, &clumps.theta, &clumps.vx, &clumps.vy, &clumps.omega, &clumps.fx, &clumps.fy,
                  &clumps.moment})
    r.same(*v, "clump");
  r.vec(clumps.rx);
  r.vec(clumps.ry);
  for (Servo& s : servos) {
    r.pod(s.velocity);
    r.pod(s.displacement);
    r.pod(s.measured);
    r.pod(s.target);
  }
  r.vec(bond_events);
  r.vec(pairs_.row_start);
  r.vec(pairs_.j);
  r.vec(pairs_.image);
  r.vec(wall_pairs_.row_start);
  r.vec(wall_pairs_.wall);
  r.vec(pair_i_);
  for (auto* v : {&pair_fs_, &pair_fdn_, &pair_fds_, &out_fx_, &out_fy_, &out_mi_, &out_mj_}) r.vec(*v);
  r.vec(rev_start_);
  r.vec(rev_pair_);
  r.vec(wall_disc_);
  for (auto* v : {&wall_fs_, &wall_fdn_, &wall_fds_, &wfx_, &wfy_, &wmd_, &wcx_, &wcy_, &wxi_, &wov_, &wpow_}) r.vec(*v);
  r.vec(wactive_);
  r.vec(bond_ia_);
  r.vec(bond_ib_);
  for (auto* v : {&bfx_, &bfy_, &bma_, &bmb_}) r.vec(*v);
  r.vec(bond_row_);
  r.vec(bond_entry_);
  r.vec(bond_flag_);
  r.vec(index_of_tag_);
  for (double* v : {&dt_, &dt_estimate_, &skin_, &max_damping_ratio_, &time_, &time_base_, &wall_power_, &max_disp_, &max_wall_disp_})
    r.pod(*v);
  for (std::int64_t* v : {&step_base_, &step_, &rebuilds_}) r.pod(*v);
  std::uint8_t flags = 0;
  r.pod(flags);
  first_kick_ = flags & 1;
  any_dashpot_ = flags & 2;
  std::uint64_t c2[2];
  r.pod(c2);
  contacts_ = static_cast<std::size_t>(c2[0]);
  wall_contacts_ = static_cast<std::size_t>(c2[1]);
  r.pod(ledger_);
}

}  // namespace ts::dem
