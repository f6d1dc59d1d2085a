// Periodic cell (PFC, YADE and LAMMPS practice): contacts act across the faces of the cell in
// x and/or y. Positions are wrapped into the cell only when the neighbour list is rebuilt, and
// each listed pair keeps the image shift found then, so the hot loop never wraps.
#pragma once

#include <cmath>

namespace ts::dem {

struct PeriodicCell {
  bool px = false, py = false;
  double xlo = 0.0, xhi = 0.0, ylo = 0.0, yhi = 0.0;

  double lx() const { return xhi - xlo; }
  double ly() const { return yhi - ylo; }
  bool any() const { return px || py; }

  // Minimum-image correction for a separation (dx, dy): returns image indices kx, ky so that
  // dx + kx*lx, dy + ky*ly is the shortest image.
  void minimum_image(double dx, double dy, int& kx, int& ky) const {
    kx = px ? static_cast<int>(-std::nearbyint(dx / lx())) : 0;
    ky = py ? static_cast<int>(-std::nearbyint(dy / ly())) : 0;
  }
  // The separation (dx, dy) replaced by its shortest image (unchanged in a direction that is not
  // periodic).
  void shorten(double& dx, double& dy) const {
    int kx = 0, ky = 0;
    minimum_image(dx, dy, kx, ky);
    dx += kx * lx();
    dy += ky * ly();
  }
  void wrap(double& x, double& y) const {
    if (px) x -= lx() * std::floor((x - xlo) / lx());
    if (py) y -= ly() * std::floor((y - ylo) / ly());
  }
};

}  // namespace ts::dem
