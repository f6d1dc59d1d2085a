#include "common/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ts::io {

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

namespace {

// "Nice" linear ticks: 1, 2 or 5 x 10^k steps, about 6 of them.
std::vector<double> nice_ticks(double lo, double hi) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / 6.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / mag;
  const double step = (r < 1.5 ? 1.0 : r < 3.5 ? 2.0 : r < 7.5 ? 5.0 : 10.0) * mag;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

SvgPlot::SvgPlot(std::string title, std::string x_label, std::string y_label, bool log_x)
    : title_(std::move(title)), xl_(std::move(x_label)), yl_(std::move(y_label)), log_x_(log_x) {}

void SvgPlot::band(const std::vector<double>& x, const std::vector<double>& lo, const std::vector<double>& hi,
                   const std::string& color, const std::string& label) {
  items_.push_back({Item::Band, x, lo, hi, color, label});
}
void SvgPlot::line(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
                   const std::string& label, bool dashed) {
  items_.push_back({Item::Line, x, y, {}, color, label, dashed});
}
void SvgPlot::points(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
                     const std::string& label) {
  items_.push_back({Item::Points, x, y, {}, color, label});
}

std::string SvgPlot::palette(std::size_t i) {
  static const char* c[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f",
                            "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};
  return c[i % 10];
}

void SvgPlot::write(const std::string& path) const {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = 0.0, y1 = -x0;
  for (const Item& it : items_) {
    for (std::size_t i = 0; i < it.x.size(); ++i) {
      if (!std::isfinite(it.x[i]) || (log_x_ && !(it.x[i] > 0.0))) continue;
      x0 = std::min(x0, it.x[i]);
      x1 = std::max(x1, it.x[i]);
      for (double v : {it.y[i], it.y2.empty() ? it.y[i] : it.y2[i]}) {
        if (!std::isfinite(v)) continue;
        y0 = std::min(y0, v);
        y1 = std::max(y1, v);
      }
    }
  }
  if (!std::isfinite(x0)) x0 = 1.0, x1 = 10.0;
  if (!(y1 > y0)) y1 = y0 + 1.0;
  y1 += 0.05 * (y1 - y0);
  double lx0 = log_x_ ? std::floor(std::log10(x0)) : x0, lx1 = log_x_ ? std::ceil(std::log10(x1)) : x1;
  if (!(lx1 > lx0)) lx1 = lx0 + 1.0;
  const double W = 820, H = 520, L = 80, R = 250, T = 50, B = 60;
  const double pw = W - L - R, ph = H - T - B;
  auto px = [&](double x) { return L + pw * ((log_x_ ? std::log10(x) : x) - lx0) / (lx1 - lx0); };
  auto py = [&](double y) { return T + ph * (1.0 - (y - y0) / (y1 - y0)); };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"28\" text-anchor=\"middle\" font-size=\"15\">" << xml_escape(title_) << "</text>\n";
  // Grid and ticks.
  if (log_x_) {
    for (int e = static_cast<int>(lx0); e <= static_cast<int>(lx1); ++e) {
      const double x = px(std::pow(10.0, e));
      o << "<line x1=\"" << x << "\" y1=\"" << T << "\" x2=\"" << x << "\" y2=\"" << T + ph << "\" stroke=\"#ddd\"/>\n";
      o << "<text x=\"" << x << "\" y=\"" << T + ph + 18 << "\" text-anchor=\"middle\">10<tspan dy=\"-6\" font-size=\"9\">" << e
        << "</tspan></text>\n";
    }
  } else {
    for (double v : nice_ticks(lx0, lx1)) {
      const double x = px(v);
      o << "<line x1=\"" << x << "\" y1=\"" << T << "\" x2=\"" << x << "\" y2=\"" << T + ph << "\" stroke=\"#ddd\"/>\n";
      o << "<text x=\"" << x << "\" y=\"" << T + ph + 18 << "\" text-anchor=\"middle\">" << num(v) << "</text>\n";
    }
  }
  for (double v : nice_ticks(y0, y1)) {
    const double y = py(v);
    o << "<line x1=\"" << L << "\" y1=\"" << y << "\" x2=\"" << L + pw << "\" y2=\"" << y << "\" stroke=\"#ddd\"/>\n";
    o << "<text x=\"" << L - 6 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">" << num(v) << "</text>\n";
  }
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << pw << "\" height=\"" << ph << "\" fill=\"none\" stroke=\"black\"/>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 15 << "\" text-anchor=\"middle\">" << xml_escape(xl_) << "</text>\n";
  o << "<text transform=\"translate(20," << T + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << xml_escape(yl_) << "</text>\n";
  o << "<g clip-path=\"url(#plot)\">\n<clipPath id=\"plot\"><rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << pw
    << "\" height=\"" << ph << "\"/></clipPath>\n";
  auto ok = [&](double x, double y) { return std::isfinite(x) && std::isfinite(y) && (!log_x_ || x > 0.0); };
  for (const Item& it : items_) {
    if (it.kind == Item::Band) {
      o << "<polygon fill=\"" << it.color << "\" fill-opacity=\"0.25\" stroke=\"none\" points=\"";
      for (std::size_t i = 0; i < it.x.size(); ++i)
        if (ok(it.x[i], it.y2[i])) o << px(it.x[i]) << "," << py(it.y2[i]) << " ";
      for (std::size_t i = it.x.size(); i-- > 0;)
        if (ok(it.x[i], it.y[i])) o << px(it.x[i]) << "," << py(it.y[i]) << " ";
      o << "\"/>\n";
    } else if (it.kind == Item::Line) {
      o << "<polyline fill=\"none\" stroke=\"" << it.color << "\" stroke-width=\"2\"" << (it.dashed ? " stroke-dasharray=\"6,4\"" : "")
        << " points=\"";
      for (std::size_t i = 0; i < it.x.size(); ++i)
        if (ok(it.x[i], it.y[i])) o << px(it.x[i]) << "," << py(it.y[i]) << " ";
      o << "\"/>\n";
    } else {
      for (std::size_t i = 0; i < it.x.size(); ++i)
        if (ok(it.x[i], it.y[i]))
          o << "<circle cx=\"" << px(it.x[i]) << "\" cy=\"" << py(it.y[i]) << "\" r=\"2.5\" fill=\"" << it.color << "\"/>\n";
    }
  }
  o << "</g>\n";
  // Legend.
  double ly = T + 8;
  for (const Item& it : items_) {
    if (it.label.empty()) continue;
    const double lx = L + pw + 14;
    if (it.kind == Item::Band)
      o << "<rect x=\"" << lx << "\" y=\"" << ly - 6 << "\" width=\"18\" height=\"10\" fill=\"" << it.color << "\" fill-opacity=\"0.25\"/>\n";
    else if (it.kind == Item::Line)
      o << "<line x1=\"" << lx << "\" y1=\"" << ly << "\" x2=\"" << lx + 18 << "\" y2=\"" << ly << "\" stroke=\"" << it.color
        << "\" stroke-width=\"2\"" << (it.dashed ? " stroke-dasharray=\"6,4\"" : "") << "/>\n";
    else
      o << "<circle cx=\"" << lx + 9 << "\" cy=\"" << ly << "\" r=\"3\" fill=\"" << it.color << "\"/>\n";
    o << "<text x=\"" << lx + 24 << "\" y=\"" << ly + 4 << "\" font-size=\"10\">" << xml_escape(it.label) << "</text>\n";
    ly += 15;
  }
  o << "</svg>\n";
  std::ofstream f(path);
  if (!f || !(f << o.str())) throw std::runtime_error(path + ": cannot write");
}

}  // namespace ts::io
