#include "calibrate/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/svg_plot.hpp"

namespace ts::calibrate {
namespace {

std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::vector<double> scaled(const std::vector<double>& v, double k) {
  std::vector<double> o;
  o.reserve(v.size());
  for (double x : v) o.push_back(x * k);
  return o;
}

// 61 log-spaced N over the series' span.
std::vector<double> span(const Series& s) {
  std::vector<double> n;
  for (int g = 0; g <= 60; ++g) n.push_back(s.n.front() * std::pow(s.n.back() / s.n.front(), g / 60.0));
  return n;
}

}  // namespace

Display display_of(const Campaign& c) {
  const bool strain = !c.settlement.empty() && std::all_of(c.settlement.begin(), c.settlement.end(), [](const Series& s) {
    return s.quantity.size() > 7 && s.quantity.compare(s.quantity.size() - 7, 7, "_strain") == 0;
  });
  if (strain && !c.options.thickness_given) return {100.0 / c.options.read.thickness_mm, "axial strain", "%"};
  return {1.0, "settlement", "mm"};
}

std::string short_label(const Series& s) {
  std::string l = "s3'=" + g4(s.confining_kpa) + " q=" + g4(s.deviator_kpa) + " f=" + g4(s.frequency_hz) + " Hz";
  if (s.quantity.find("strain") == std::string::npos) l += " " + s.source;
  return l;
}

std::string law_short(const laws::Law& law) {
  const laws::FamilyInfo& fi = laws::info(law.family);
  std::string o;
  for (int k = 0; k < fi.n_params; ++k) o += (k ? " " : "") + std::string(fi.param_names[k]) + "=" + g4(law.p[static_cast<std::size_t>(k)]);
  return o;
}

void write_plots(const Campaign& c, const std::string& dir) {
  const Fit& b = c.best();
  const Display d = display_of(c);
  const std::string law = laws::info(b.family).name + std::string(" x ") + factors_name(b.factors) + " factors";
  {
    io::SvgPlot p(d.quantity + " at the reference (" + law + ")", "load cycles N", d.axis(), true);
    p.band(c.bands.n, scaled(c.bands.p10, d.per_mm), scaled(c.bands.p90, d.per_mm), "#4e79a7", "P10-P90 band");
    std::vector<double> best;
    for (double n : c.bands.n) best.push_back(d.per_mm * b.law.value(n));
    p.line(c.bands.n, best, "#000000", "best fit (P50 law)");
    for (std::size_t i = 0; i < c.settlement.size(); ++i) {
      const Series& s = c.settlement[i];
      p.points(s.n, scaled(s.y, d.per_mm / b.factor(s)), io::SvgPlot::palette(i), short_label(s) + " / G");
    }
    p.write(dir + "/fit.svg");
  }
  io::SvgPlot all("Each condition: data and joint model (" + law + ")", "load cycles N", d.axis(), true);
  io::SvgPlot res("Residuals of the joint fit (" + law + ")", "load cycles N", "measured - model, " + d.axis(), true);
  io::SvgPlot pvm("Predicted vs measured (" + law + ")", "measured " + d.axis(), "predicted " + d.axis(), false);
  double top = 0.0;
  for (std::size_t i = 0; i < c.settlement.size(); ++i) {
    const Series& s = c.settlement[i];
    const std::string col = io::SvgPlot::palette(i);
    std::vector<double> n = span(s), y, own, r, yh;
    for (double x : n) y.push_back(d.per_mm * b.predict(s, x));
    for (std::size_t k = 0; k < s.n.size(); ++k) {
      yh.push_back(d.per_mm * b.predict(s, s.n[k]));
      r.push_back(d.per_mm * s.y[k] - yh.back());
      top = std::max(top, std::max(d.per_mm * s.y[k], yh.back()));
    }
    all.points(s.n, scaled(s.y, d.per_mm), col, short_label(s));
    all.line(n, y, col, "");
    res.points(s.n, r, col, short_label(s));
    pvm.points(scaled(s.y, d.per_mm), yh, col, short_label(s));
    // One small chart per condition.
    io::SvgPlot one(short_label(s), "load cycles N", d.axis(), true);
    one.points(s.n, scaled(s.y, d.per_mm), "#000000", "data");
    one.line(n, y, "#e15759", "joint model");
    for (const ConditionFits& cf : c.per_condition) {
      if (cf.series != i || cf.fits.empty()) continue;
      const auto own_best = std::min_element(cf.fits.begin(), cf.fits.end(), [](const Fit& a, const Fit& z) { return a.aic < z.aic; });
      for (double x : n) own.push_back(d.per_mm * own_best->law.value(x));
      one.line(n, own, "#4e79a7", std::string("own fit (") + laws::info(own_best->family).name + ")", true);
    }
    char name[32];
    std::snprintf(name, sizeof name, "/cond_%02zu.svg", i + 1);
    one.write(dir + name);
  }
  all.write(dir + "/conditions.svg");
  res.line({c.bands.n.front(), c.bands.n.back()}, {0.0, 0.0}, "#000000", "zero");
  res.write(dir + "/residuals.svg");
  pvm.line({0.0, top}, {0.0, top}, "#000000", "1:1");
  pvm.write(dir + "/predicted.svg");
}

}  // namespace ts::calibrate
