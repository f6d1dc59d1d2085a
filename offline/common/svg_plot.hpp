// Minimal SVG line/scatter plots with a logarithmic or linear x axis (calibration plots,
// reports). Self-contained SVG 1.1 that browsers and Inkscape open; no scripting.
#pragma once

#include <string>
#include <vector>

namespace ts::io {

// Text for XML/HTML: &, < and > escaped (SVG plots, HTML reports).
std::string xml_escape(const std::string& s);

class SvgPlot {
 public:
  SvgPlot(std::string title, std::string x_label, std::string y_label, bool log_x);
  void band(const std::vector<double>& x, const std::vector<double>& lo, const std::vector<double>& hi,
            const std::string& color, const std::string& label);
  void line(const std::vector<double>& x, const std::vector<double>& y, const std::string& color, const std::string& label,
            bool dashed = false);
  void points(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
              const std::string& label);
  // Throws std::runtime_error when the file cannot be written.
  void write(const std::string& path) const;
  // A colour from a fixed qualitative palette (Tableau 10), cycling.
  static std::string palette(std::size_t i);

 private:
  struct Item {
    enum Kind { Band, Line, Points } kind;
    std::vector<double> x, y, y2;
    std::string color, label;
    bool dashed = false;
  };
  std::string title_, xl_, yl_;
  bool log_x_;
  std::vector<Item> items_;
};

}  // namespace ts::io
