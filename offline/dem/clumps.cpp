#include "dem/clumps.hpp"

#include <algorithm>
#include <cmath>

namespace ts::dem {
namespace {

struct Accumulator {
  double area = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0;  // sums of 1, x, y, x^2 + y^2 over area
};

bool inside(const Circle& c, double x, double y) {
  const double dx = x - c.x, dy = y - c.y;
  return dx * dx + dy * dy <= c.r * c.r;
}

// Square [x0, x0 + h] x [y0, y0 + h] fully inside one circle (circles are convex, so all four
// corners inside suffices), possibly cut, or fully outside all circles.
void visit(const std::vector<Circle>& cs, double x0, double y0, double h, int depth,
           Accumulator& acc) {
  const double xc = x0 + 0.5 * h, yc = y0 + 0.5 * h;
  bool touches = false;
  for (const Circle& c : cs) {
    if (inside(c, x0, y0) && inside(c, x0 + h, y0) && inside(c, x0, y0 + h) &&
        inside(c, x0 + h, y0 + h)) {
      const double a = h * h;
      acc.area += a;
      acc.sx += a * xc;
      acc.sy += a * yc;
      acc.sxx += a * (xc * xc + yc * yc) + a * h * h / 6.0;  // square's own polar moment
      return;
    }
    // Distance from the circle centre to the square.
    const double dx = std::max({x0 - c.x, 0.0, c.x - (x0 + h)});
    const double dy = std::max({y0 - c.y, 0.0, c.y - (y0 + h)});
    touches = touches || dx * dx + dy * dy < c.r * c.r;
  }
  if (!touches) return;
  if (depth == 0) {
    for (const Circle& c : cs) {
      if (inside(c, xc, yc)) {
        const double a = h * h;
        acc.area += a;
        acc.sx += a * xc;
        acc.sy += a * yc;
        acc.sxx += a * (xc * xc + yc * yc) + a * h * h / 6.0;
        return;
      }
    }
    return;
  }
  const double g = 0.5 * h;
  visit(cs, x0, y0, g, depth - 1, acc);
  visit(cs, x0 + g, y0, g, depth - 1, acc);
  visit(cs, x0, y0 + g, g, depth - 1, acc);
  visit(cs, x0 + g, y0 + g, g, depth - 1, acc);
}

}  // namespace

AreaProperties union_properties(const std::vector<Circle>& circles, int depth) {
  AreaProperties p;
  if (circles.empty()) return p;
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (const Circle& c : circles) {
    xmin = std::min(xmin, c.x - c.r);
    ymin = std::min(ymin, c.y - c.r);
    xmax = std::max(xmax, c.x + c.r);
    ymax = std::max(ymax, c.y + c.r);
  }
  const double h = std::max(xmax - xmin, ymax - ymin);
  Accumulator acc;
  visit(circles, xmin, ymin, h, depth, acc);
  p.area = acc.area;
  p.cx = acc.sx / acc.area;
  p.cy = acc.sy / acc.area;
  p.polar = acc.sxx - acc.area * (p.cx * p.cx + p.cy * p.cy);
  return p;
}

}  // namespace ts::dem
