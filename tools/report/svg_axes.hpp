// Template part of svg.hpp: axes with grid lines and tick labels.
#pragma once

#include "table.hpp"

namespace ts::report {

template <class Label>
void axes(std::ostream& o, const Frame& f, const Scale& x, const Scale& y, const std::vector<double>& xt,
          const std::vector<double>& yt, Label xlabel, const std::string& xtitle, const std::string& ytitle) {
  o << "<g class=\"grid\">";
  for (double v : yt) {
    o << "<line x1=\"" << f.x0() << "\" x2=\"" << f.x1() << "\" y1=\"" << y(v) << "\" y2=\"" << y(v) << "\"/>";
  }
  o << "</g><g class=\"axis\">";
  o << "<line x1=\"" << f.x0() << "\" x2=\"" << f.x1() << "\" y1=\"" << f.y0() << "\" y2=\"" << f.y0() << "\"/>";
  o << "<line x1=\"" << f.x0() << "\" x2=\"" << f.x0() << "\" y1=\"" << f.y0() << "\" y2=\"" << f.y1() << "\"/>";
  for (double v : yt) {
    o << "<text x=\"" << f.x0() - 6 << "\" y=\"" << y(v) + 4 << "\" text-anchor=\"end\">" << planning::sig(v, 3)
      << "</text>";
  }
  for (double v : xt) {
    o << "<line x1=\"" << x(v) << "\" x2=\"" << x(v) << "\" y1=\"" << f.y0() << "\" y2=\"" << f.y0() + 4 << "\"/>";
    o << "<text x=\"" << x(v) << "\" y=\"" << f.y0() + 18 << "\" text-anchor=\"middle\">" << xml_escape(xlabel(v))
      << "</text>";
  }
  o << "<text x=\"" << (f.x0() + f.x1()) / 2 << "\" y=\"" << f.height - 6 << "\" text-anchor=\"middle\" class=\"title\">"
    << xml_escape(xtitle) << "</text>";
  o << "<text transform=\"translate(14," << (f.y0() + f.y1()) / 2 << ") rotate(-90)\" text-anchor=\"middle\" class=\"title\">"
    << xml_escape(ytitle) << "</text></g>";
}

}  // namespace ts::report
