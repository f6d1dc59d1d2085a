#include "calibrate/holdout.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace ts::calibrate {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Groups of series indices held out together.
std::vector<std::vector<std::size_t>> folds(const std::vector<Series>& data, bool by_level) {
  std::vector<std::vector<std::size_t>> out;
  if (!by_level) {
    for (std::size_t i = 0; i < data.size(); ++i) out.push_back({i});
    return out;
  }
  std::map<std::pair<double, double>, std::vector<std::size_t>> g;
  for (std::size_t i = 0; i < data.size(); ++i) g[{data[i].confining_kpa, data[i].deviator_kpa}].push_back(i);
  for (auto& [k, v] : g) out.push_back(v);
  return out;
}

}  // namespace

Holdout holdout(const std::vector<Series>& data, const FitOptions& opt) {
  Holdout h;
  for (bool by_level : {false, true}) {
    const auto groups = folds(data, by_level);
    if (groups.size() < 2) continue;
    for (Factors fam : {Factors::Power, Factors::StressRatio}) {
      HoldoutSummary sum;
      sum.mode = by_level ? "stress level" : "condition";
      sum.factors = factors_name(fam);
      std::vector<double> err, perr;
      int unfit = 0;
      for (const auto& held : groups) {
        std::vector<Series> train;
        for (std::size_t i = 0; i < data.size(); ++i)
          if (std::find(held.begin(), held.end(), i) == held.end()) train.push_back(data[i]);
        FitOptions o = opt;
        o.factors = fam;
        o.fit_exponents = true;
        if (fam == Factors::StressRatio && !stress_ratio_unfit(train, o).empty()) {
          ++unfit;
          continue;
        }
        const Fit f = fit_law(train, o);
        FitOptions po = opt;
        po.factors = Factors::Power;
        po.fit_exponents = false;
        po.load_exponent = 0.0;  // G = 1 for every condition
        const Fit pooled = fit_law(train, po);
        for (std::size_t i : held) {
          const Series& s = data[i];
          HoldoutRow r;
          r.mode = sum.mode;
          r.factors = sum.factors;
          r.label = s.label;
          r.measured = s.y.back();
          r.predicted = f.predict(s, s.n.back());
          r.pooled = pooled.predict(s, s.n.back());
          r.error = std::fabs(r.predicted - r.measured) / r.measured;
          r.pooled_error = std::fabs(r.pooled - r.measured) / r.measured;
          err.push_back(r.error);
          perr.push_back(r.pooled_error);
          h.rows.push_back(r);
        }
      }
      sum.series = static_cast<int>(err.size());
      sum.median_error = median(err);
      sum.median_pooled_error = median(perr);
      if (unfit > 0) sum.note = std::to_string(unfit) + " fold(s) left too few q/s3' levels for the family";
      h.summary.push_back(sum);
    }
  }
  return h;
}

}  // namespace ts::calibrate
