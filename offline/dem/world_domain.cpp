// World: the domain. A free disc whose centre has left SolverSettings::domain is retired at a
// neighbour rebuild (Domain in world.hpp): it stays where it left, at rest, in no contact, and
// what it carried is booked, so the ledger still closes:
//   EnergyLedger::lost += 1/2 m v^2 + 1/2 I w^2       (synchronous velocity, inertial masses: as
//                                                      World::energy counts it)
//                       + the stored energy of the contacts and intact bonds among the discs
//                         retired together (the bonds become BondBreak::Lost, not a break).
// A disc goes only with everything it touches or is bonded to: a leaving disc that still touches
// a wall or a disc inside the domain, or is bonded to one, or touches or is bonded to such a
// leaving disc, waits. Taking it alone would remove a force from a body that stays, whose
// synchronous velocity v + dt/2 F/m, and so the ledger's kinetic energy, would jump by
// dt/2 F.v: O(dt) in the body's absolute speed, 1e-4 of the energy in a test. Within a set
// retired together the internal forces sum to zero and only relative motion enters.
// Called at the top of rebuild(), before the neighbour lists are rebuilt: pair_ov_, the wall
// entries and the bond forces are still those of the last force pass, the ones World::energy
// reads.
#include <algorithm>

#include "dem/world.hpp"

namespace ts::dem {

void World::retire_lost() {
  const std::size_t n = std::min(discs.size(), setup_discs_);
  std::vector<std::uint8_t> leaving;
  for (std::size_t i = 0; i < n; ++i) {
    if (discs.fixed[i] != 0 || discs.prescribed[i] != 0) continue;
    if (!outside_domain(discs.x[i], discs.y[i])) continue;
    if (leaving.empty()) leaving.assign(n, 0);
    leaving[i] = 1;
  }
  if (leaving.empty()) return;

  // Held back: a leaving disc in touch with a wall or with a disc that stays (1), and, through
  // contacts and intact bonds, every leaving disc connected to one (to a fixed point).
  struct Link {
    std::size_t a, b;
  };
  std::vector<Link> links;  // contacts and intact bonds between two leaving discs
  auto meet = [&](std::size_t i, std::size_t j) {
    if (leaving[i] && leaving[j]) links.push_back({i, j});
    else if (leaving[i] || leaving[j]) leaving[leaving[i] ? i : j] = 2;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      if (pair_ov_[pu] >= 0.0) meet(i, static_cast<std::size_t>(pairs_.j[pu]));
    }
    if (!leaving[i]) continue;
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q)
      if (wactive_[static_cast<std::size_t>(q)]) leaving[i] = 2;
  }
  for (std::size_t b = 0; b < std::min(bonds.size(), setup_bonds_); ++b) {
    if (bonds.state[b]) continue;
    meet(static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(bonds.tag_a[b])]),
         static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(bonds.tag_b[b])]));
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (const Link& l : links)
      if ((leaving[l.a] == 2) != (leaving[l.b] == 2)) {
        leaving[l.a] = leaving[l.b] = 2;
        changed = true;
      }
  }
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (leaving[i] == 2) leaving[i] = 0;
    any = any || leaving[i];
  }
  if (!any) return;

  // The contacts and bonds among the discs retired together: counted once each.
  double stored = 0.0;
  std::vector<double> share(n, 0.0);  // per leaving disc, for its record
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t p = pairs_.row_start[i]; p < pairs_.row_start[i + 1]; ++p) {
      const std::size_t pu = static_cast<std::size_t>(p);
      const std::size_t j = static_cast<std::size_t>(pairs_.j[pu]);
      if (!leaving[i]) continue;  // a contact of a retiring disc is with another (above)
      const double e = pair_energy(i, pu);
      stored += e;
      share[i] += 0.5 * e;  // half each: the record does not depend on the discs' order
      share[j] += 0.5 * e;
    }
    if (!leaving[i]) continue;
    for (std::int32_t q = wall_pairs_.row_start[i]; q < wall_pairs_.row_start[i + 1]; ++q) {
      const double e = wall_energy(i, static_cast<std::size_t>(q));
      stored += e;
      share[i] += e;
    }
  }
  std::vector<std::int64_t> bonds_of(n, 0);
  for (std::size_t b = 0; b < std::min(bonds.size(), setup_bonds_); ++b) {
    if (bonds.state[b]) continue;
    const std::size_t ia = static_cast<std::size_t>(index_of_tag_[static_cast<std::size_t>(bonds.tag_a[b])]);
    if (!leaving[ia]) continue;  // and so is ib (above)
    const double e = bond_energy(b);
    stored += e;
    share[ia] += e;
    ++bonds_of[ia];
    bonds.state[b] = static_cast<std::uint8_t>(BondBreak::Lost);
    bonds.fn[b] = bonds.fs[b] = bonds.moment[b] = 0.0;
  }

  // In tag order, so the record does not depend on the discs' current (Morton) order.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n; ++i)
    if (leaving[i]) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return discs.tag[a] < discs.tag[b]; });
  double kinetic = 0.0;
  for (std::size_t i : order) {
    double vx, vy, w;
    sync_velocity(i, vx, vy, w);
    const double k = 0.5 * (vx * vx + vy * vy) / discs.inv_mass[i] + 0.5 * w * w / discs.inv_inertia[i];
    kinetic += k;
    LostDisc r;
    r.step = step_;
    r.time = time_;
    r.id = discs.id[i];
    r.grain = discs.grain[i];
    r.tag = discs.tag[i];
    r.x = discs.x[i];
    r.y = discs.y[i];
    r.vx = vx;
    r.vy = vy;
    r.radius = discs.radius[i];
    r.energy = k + share[i];
    r.bonds = bonds_of[i];
    lost.push_back(r);
    discs.fixed[i] = kLostDisc;
    discs.vx[i] = discs.vy[i] = discs.omega[i] = 0.0;
    discs.fx[i] = discs.fy[i] = discs.moment[i] = 0.0;
  }
  if (settings.track_energy) ledger_.lost += kinetic + stored;
}

}  // namespace ts::dem
