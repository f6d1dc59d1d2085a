#include "dem/loads.hpp"

#include <stdexcept>
#include <string>

#include "dem/world.hpp"

namespace ts::dem {

void setup_drives(World& w) {
  for (const VelocityDrive& d : w.drives) {
    const std::size_t i = w.index_of_tag(d.disc_tag);
    if (w.discs.fixed[i] == 2) {
      throw std::invalid_argument("velocity drive on disc " + std::to_string(w.discs.id[i]) +
                                  ": the disc is a clump member (it moves with its clump)");
    }
    w.discs.prescribed[i] |= d.dofs;
  }
}

void apply_loads(World& w) {
  const double t = w.time();
  Discs& d = w.discs;
  Clumps& c = w.clumps;
  // Loads on a body add up: clear the bodies that have any, then sum.
  for (const BodyLoad& l : w.loads) {
    if (l.clump >= 0) {
      const std::size_t k = static_cast<std::size_t>(l.clump);
      c.ext_fx[k] = c.ext_fy[k] = c.ext_m[k] = 0.0;
    } else {
      const std::size_t i = w.index_of_tag(l.disc_tag);
      d.ext_fx[i] = d.ext_fy[i] = d.ext_m[i] = 0.0;
    }
  }
  for (const BodyLoad& l : w.loads) {
    const double f = l.history.at(t);
    double* fx;
    double* fy;
    double* m;
    if (l.clump >= 0) {
      const std::size_t k = static_cast<std::size_t>(l.clump);
      fx = &c.ext_fx[k], fy = &c.ext_fy[k], m = &c.ext_m[k];
    } else {
      const std::size_t i = w.index_of_tag(l.disc_tag);
      fx = &d.ext_fx[i], fy = &d.ext_fy[i], m = &d.ext_m[i];
    }
    *fx += f * l.fx;
    *fy += f * l.fy;
    *m += f * l.moment;
  }
  const double mid = t + 0.5 * w.dt();
  for (const VelocityDrive& v : w.drives) {
    const std::size_t i = w.index_of_tag(v.disc_tag);
    const double f = v.history.at(mid);
    if (v.dofs & VelocityDrive::X) d.vx[i] = f * v.vx;
    if (v.dofs & VelocityDrive::Y) d.vy[i] = f * v.vy;
    if (v.dofs & VelocityDrive::Rotation) d.omega[i] = f * v.omega;
  }
}

}  // namespace ts::dem
