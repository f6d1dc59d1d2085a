// Measured settlement on real curves: Sun, Indraratna & Nimbalkar (2016) cyclic triaxial tests
// (calibration_data/), leave one condition out. Each of the 14 conditions at 5-30 Hz (above,
// the tests collapse: the paper's plastic-collapse regime, which no factor model covers) is held
// out in turn; the hyperbolic joint fit on the other 13 (tracksettle-offline fit's calibrator,
// with its load, confinement and frequency factors and its bootstrap P10/P90 bands) is the
// runtime's calibration. The held-out curve's first points (N <= N_split cycles) are then
// assimilated as measurements by the runtime's posterior (runtime/posterior.hpp: prior from the
// fold's P10-P90 spread, sigma = the digitisation's reading error), and the P50 prediction of its
// later points (N > N_split) with the posterior is compared with the calibration's alone.
// N_split = 1000 and 10,000 are checked; N_split = 100 is printed and NOT checked: measured,
// the scale factor learnt from the first 100 cycles (the initial compaction) makes the later
// points worse in 11 of 14 conditions (median RMSE x 1.5): one scale factor cannot carry a
// curve whose early shape differs from the calibration's (runtime/README.md says so; a second,
// shape parameter is not built). Field measurements come every few weeks, 10^5 or more cycles
// apart, far past that stage.
// (Built only with the offline part: it needs the calibrator.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate/data.hpp"
#include "calibrate/fit.hpp"
#include "posterior.hpp"

using namespace ts::calibrate;

namespace {

const std::string kSun =
    std::string(TRACKSETTLE_SOURCE_DIR) + "/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv";

double rms(const std::vector<double>& e) {
  double s = 0.0;
  for (double x : e) s += x * x;
  return std::sqrt(s / static_cast<double>(e.size()));
}

}  // namespace

TEST_CASE("Sun et al. (2016), leave one condition out: assimilating a curve's first points improves its later ones",
          "[runtime][measurement][sun2016]") {
  ReadOptions ro;
  std::vector<Series> all;
  for (Series& s : read_csv(kSun, ro))
    if (s.frequency_hz <= 30.0) all.push_back(std::move(s));
  REQUIRE(all.size() == 14);
  // Reading error of the digitised figures: about 2 % of the 0.35 strain full scale
  // (calibration_data/README.md), 0.007 x 300 mm = 2.1 mm: the measurements' sigma.
  const double sigma_mm = 0.02 * 0.35 * ro.thickness_mm;
  for (const double split : {100.0, 1000.0, 10000.0}) {
    INFO("N_split " << split);
    const double kSplit = split;  // cycles: measured up to here, predicted beyond
    std::vector<double> ratio;
    int improved = 0;
    std::printf("Sun et al. 2016, leave one condition out, hyperbolic law; first points N <= %.0f assimilated "
                "(sigma %.1f mm)\n  %-58s %6s %6s %9s %9s\n",
                kSplit, sigma_mm, "held-out condition", "sigma0", "theta", "RMSE cal", "RMSE post");
    for (std::size_t h = 0; h < all.size(); ++h) {
      std::vector<Series> train;
      for (std::size_t i = 0; i < all.size(); ++i)
        if (i != h) train.push_back(all[i]);
      FitOptions o;
      o.family = ts::laws::Family::Hyperbolic;
      const Fit f = fit_law(train, o);
      // The fold's P10/P90 reference curves as the calibrator stores them (block bootstrap by
      // condition; 40 replicates here, enough for a spread), hence the runtime's prior.
      const Bands b = bootstrap(train, o, f, 40, 1e6, 0.0);
      const double sigma0 = ts::runtime::prior_sigma_ln({b.law_p10, b.law_p50, b.law_p90});
      const Series& s = all[h];
      ts::runtime::Posterior post;
      std::vector<double> e_cal, e_post;
      for (std::size_t k = 0; k < s.n.size(); ++k)
        if (s.n[k] <= kSplit) ts::runtime::assimilate(post, sigma0, f.predict(s, s.n[k]), s.y[k], sigma_mm);
      REQUIRE(post.measurements >= 3);
      for (std::size_t k = 0; k < s.n.size(); ++k) {
        if (s.n[k] <= kSplit) continue;
        const double forecast = f.predict(s, s.n[k]);
        e_cal.push_back(forecast - s.y[k]);
        e_post.push_back(post.theta[1] * forecast - s.y[k]);
      }
      REQUIRE(e_cal.size() >= 5);
      const double r_cal = rms(e_cal), r_post = rms(e_post);
      ratio.push_back(r_post / r_cal);
      improved += r_post < r_cal;
      std::printf("  %-58s %6.3f %6.3f %8.2f  %8.2f\n", s.label.c_str(), sigma0, post.theta[1], r_cal, r_post);
    }
    std::vector<double> sorted = ratio;
    std::sort(sorted.begin(), sorted.end());
    const double med = 0.5 * (sorted[6] + sorted[7]);
    std::printf("  improved in %d of 14 conditions; median RMSE ratio posterior / calibration %.3f\n", improved, med);
    // No closed form for a prediction error: the bars are what the check is for. Most held-out
    // conditions must be predicted better, and the median error must fall clearly (measured:
    // 10 of 14, median ratio 0.34 at N_split = 1000; 10 of 14, 0.24 at 10,000).
    if (kSplit < 1000.0) continue;
    CHECK(improved >= 10);
    CHECK(med < 0.5);
  }
}
