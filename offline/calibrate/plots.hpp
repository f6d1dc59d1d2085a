// The calibration's pictures (SVG, log-N axes) in the units of the data: triaxial strain in %
// when the data are strains and no layer thickness was given (the mm of a default 300 mm
// layer would be a fictitious settlement), else settlement in mm.
#pragma once

#include <string>

#include "calibrate/campaign.hpp"

namespace ts::calibrate {

struct Display {
  double per_mm = 1.0;        // display value = mm x per_mm
  std::string quantity, unit; // "axial strain", "%" or "settlement", "mm"
  std::string axis() const { return quantity + " (" + unit + ")"; }
};
Display display_of(const Campaign& c);

// A condition as a short label: "s3'=10 q=230 f=10 Hz" (plus the quantity when not strain).
std::string short_label(const Series& s);
// A law with 4 significant digits per parameter (the stored text keeps full precision).
std::string law_short(const laws::Law& law);

// fit.svg (reference curve, band, data / G), conditions.svg (all conditions on one chart),
// cond_NN.svg (one small chart per condition: data, joint model, its own best fit),
// residuals.svg (residual vs N) and predicted.svg (predicted vs measured, 1:1 line).
void write_plots(const Campaign& c, const std::string& dir);

}  // namespace ts::calibrate
