#include "dem/picture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/svg_plot.hpp"
#include "dem/world.hpp"

namespace ts::dem {
namespace {

// A well-spread colour per grain id: hue by the golden angle, two lightness levels.
std::string grain_colour(std::int64_t grain) {
  if (grain <= 0) return "#9a9a9a";
  const double hue = std::fmod(static_cast<double>(grain) * 137.50776, 360.0);
  const int light = grain % 2 ? 58 : 44;
  char buf[40];
  std::snprintf(buf, sizeof buf, "hsl(%.1f,62%%,%d%%)", hue, light);
  return buf;
}

struct View {
  double x0, x1, y0, y1, scale, top_px;
  double px(double x) const { return (x - x0) * scale; }
  double py(double y) const { return top_px + (y1 - y) * scale; }
};

View make_view(const World& w, const PictureOptions& o) {
  View v{o.x_min, o.x_max, o.y_min, o.y_max, 1.0, o.title.empty() ? 0.0 : (o.subtitle.empty() ? 24.0 : 42.0)};
  if (!(o.x_max > o.x_min) || !(o.y_max > o.y_min)) {
    const auto& d = w.discs;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (d.fixed[i] == kLostDisc) continue;  // retired outside the domain: not in the picture
      x0 = std::min(x0, d.x[i] - d.radius[i]);
      x1 = std::max(x1, d.x[i] + d.radius[i]);
      y0 = std::min(y0, d.y[i] - d.radius[i]);
      y1 = std::max(y1, d.y[i] + d.radius[i]);
    }
    // Walls inside a margin around the discs widen the view (a box's base and sides, a plate
    // resting on top), walls far above do not.
    const double margin = d.size() ? 0.08 * std::max(x1 - x0, y1 - y0) : 1.0;
    for (const Wall& s : w.walls) {
      for (const Vec2& p : {s.p1, s.p2}) {
        if (d.size() && (p.y > y1 + margin || p.y < y0 - margin || p.x > x1 + margin || p.x < x0 - margin)) continue;
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      }
    }
    for (const PictureShape& sh : o.underlay)
      for (const Vec2& p : sh.points) x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    if (!(x1 > x0)) x0 = -0.5, x1 = 0.5;
    if (!(y1 > y0)) y0 = -0.5, y1 = 0.5;
    const double pad = 0.03 * std::max(x1 - x0, y1 - y0);
    v.x0 = x0 - pad, v.x1 = x1 + pad, v.y0 = y0 - pad, v.y1 = y1 + pad;
  }
  v.scale = o.width_px / (v.x1 - v.x0);
  return v;
}

}  // namespace

std::string picture_svg(const World& w, const PictureOptions& o) {
  const View v = make_view(w, o);
  const double wpx = o.width_px, hpx = v.top_px + (v.y1 - v.y0) * v.scale;
  std::ostringstream s;
  s.precision(6);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << wpx << "\" height=\"" << hpx << "\" viewBox=\"0 0 "
    << wpx << ' ' << hpx << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!o.title.empty())
    s << "<text x=\"6\" y=\"17\" font-family=\"sans-serif\" font-size=\"14\">" << io::xml_escape(o.title) << "</text>\n";
  if (!o.subtitle.empty())
    s << "<text x=\"6\" y=\"35\" font-family=\"sans-serif\" font-size=\"12\">" << io::xml_escape(o.subtitle) << "</text>\n";
  s << "<defs><clipPath id=\"view\"><rect x=\"0\" y=\"" << v.top_px << "\" width=\"" << wpx << "\" height=\""
    << hpx - v.top_px << "\"/></clipPath></defs>\n<g clip-path=\"url(#view)\">\n";
  if (!o.underlay.empty()) {
    s << "<g stroke=\"#666\" stroke-width=\"0.3\">\n";
    for (const PictureShape& sh : o.underlay) {
      s << "<polygon fill=\"" << sh.fill << "\" points=\"";
      for (const Vec2& p : sh.points) s << v.px(p.x) << ',' << v.py(p.y) << ' ';
      s << "\"/>\n";
    }
    s << "</g>\n";
  }
  s << "<g stroke=\"" << (o.faint_discs ? "#bbb" : "#333") << "\" stroke-width=\"0.4\">\n";
  const auto& d = w.discs;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d.fixed[i] == kLostDisc) continue;
    s << "<circle cx=\"" << v.px(d.x[i]) << "\" cy=\"" << v.py(d.y[i]) << "\" r=\"" << d.radius[i] * v.scale
      << "\" fill=\"" << (o.faint_discs ? std::string("#eeeeee") : grain_colour(d.grain[i])) << "\"/>\n";
  }
  s << "</g>\n<g stroke=\"#555\" stroke-width=\"4\" stroke-linecap=\"round\">\n";
  for (const Wall& x : w.walls) {
    s << "<line x1=\"" << v.px(x.p1.x) << "\" y1=\"" << v.py(x.p1.y) << "\" x2=\"" << v.px(x.p2.x) << "\" y2=\""
      << v.py(x.p2.y) << "\"/>\n";
  }
  s << "</g>\n";
  if (o.forces) {
    const std::vector<ContactView> c = w.contacts();
    double fmax = 0.0;
    for (const ContactView& k : c) fmax = std::max(fmax, std::fabs(k.fn));
    s << "<g stroke=\"#000\" stroke-linecap=\"round\">\n";
    for (const ContactView& k : c) {
      const double width = fmax > 0.0 ? o.force_px * std::fabs(k.fn) / fmax : 0.0;
      if (width < 0.05) continue;
      s << "<line x1=\"" << v.px(k.xi) << "\" y1=\"" << v.py(k.yi) << "\" x2=\"" << v.px(k.xj) << "\" y2=\""
        << v.py(k.yj) << "\" stroke-width=\"" << width << "\"/>\n";
    }
    s << "</g>\n";
  }
  if (!o.marks.empty()) {
    s << "<g stroke=\"none\">\n";
    for (const PictureMark& m : o.marks)
      s << "<circle cx=\"" << v.px(m.at.x) << "\" cy=\"" << v.py(m.at.y) << "\" r=\"" << o.mark_px << "\" fill=\"" << m.colour
        << "\"/>\n";
    s << "</g>\n";
  }
  s << "</g>\n</svg>\n";
  return s.str();
}

void write_picture(const std::string& path, const World& w, const PictureOptions& o) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << picture_svg(w, o);
    if (!f) throw std::runtime_error(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": rename failed");
}

}  // namespace ts::dem
