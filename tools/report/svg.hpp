// Small inline-SVG charts for the line report: axes with round ticks, and the two chart kinds
// (settlement along a line against its limits; one segment's forecast band over time).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace ts::report {

// Round tick values covering [lo, hi] (1, 2 or 5 times a power of ten apart, about n of them).
std::vector<double> nice_ticks(double lo, double hi, int n);
std::string xml_escape(const std::string& s);

// A linear map from data to pixels on one axis.
struct Scale {
  double d0 = 0, d1 = 1, p0 = 0, p1 = 1;
  double operator()(double v) const { return p0 + (v - d0) * (p1 - p0) / (d1 - d0); }
  double per_unit() const { return (p1 - p0) / (d1 - d0); }
};

struct Frame {  // plot area inside the SVG
  double width = 960, height = 320, left = 64, right = 16, top = 20, bottom = 44;
  double x0() const { return left; }
  double x1() const { return width - right; }
  double y0() const { return height - bottom; }
  double y1() const { return top; }
};

// Axes, grid and labels; x labels by `xlabel(v)`.
template <class Label>
void axes(std::ostream& o, const Frame& f, const Scale& x, const Scale& y, const std::vector<double>& xt,
          const std::vector<double>& yt, Label xlabel, const std::string& xtitle, const std::string& ytitle);

}  // namespace ts::report

#include "svg_axes.hpp"
