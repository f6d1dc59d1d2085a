#include "forecast.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "timefmt.hpp"

namespace ts::planning {

Forecaster::Forecaster(const std::map<std::int64_t, CalibrationInfo>& calibrations, const runtime::Settings& settings)
    : settings_(settings) {
  for (const auto& [id, c] : calibrations) engines_.emplace(id, std::make_unique<runtime::Engine>(c.cal, settings));
  if (engines_.empty()) throw std::runtime_error("no calibration in table `calibration`");
}

const runtime::Engine& Forecaster::engine(const PlanSegment& s) const {
  auto it = s.has_state ? engines_.find(s.calibration_id) : engines_.end();
  if (it == engines_.end()) return *engines_.rbegin()->second;  // the newest
  return *it->second;
}

const runtime::Calibration& Forecaster::calibration(const PlanSegment& s) const { return engine(s).calibration(); }

double Forecaster::load_factor(const PlanSegment& s, const Traffic& t) const {
  const double n = calibration(s).load_exponent;
  double F = s.mean_factor * std::pow(t.load_ratio, n);
  if (t.heavy_axle_t > 0.0 && !s.bins.empty()) {
    // Ratio of the traffic's load factor with the loaded axles changed to the one counted.
    double heaviest = 0.0;
    for (const Bin& b : s.bins) {
      if (b.axles > 0) heaviest = std::max(heaviest, b.axle_t);
    }
    double before = 0.0, after = 0.0;
    for (const Bin& b : s.bins) {
      const double w = static_cast<double>(b.axles);
      const double a = b.axle_t;
      const double a_new = a > 0.5 * heaviest ? a * t.heavy_axle_t / heaviest : a;
      before += w * std::pow(a / settings_.reference_axle_t, n);
      after += w * std::pow(a_new / settings_.reference_axle_t, n);
    }
    if (before > 0.0) F *= after / before;
  } else if (t.heavy_axle_t > 0.0) {
    // No counted mix: the uniform axle load that gives the stored factor is the loaded one.
    const double a_eq = mean_axle_t(s, settings_, n);
    if (a_eq > 0.0) F *= std::pow(t.heavy_axle_t / a_eq, n);
  }
  return F;
}

Dates Forecaster::dates(const runtime::Engine& e, runtime::Segment& scratch) const {
  const runtime::Prediction p = e.predict(scratch, -1.0);
  return {p.limit_p10_utime, p.limit_p50_utime, p.limit_p90_utime};
}

namespace {
runtime::Segment scratch_of(const PlanSegment& s, double factor, double rate, double limit_mm) {
  runtime::Segment x;
  x.limit_mm = limit_mm > 0.0 ? limit_mm : s.limit_mm;
  x.warning_mm = s.warning_mm;
  x.settlement_mm = s.state_mm;
  x.posterior = s.posterior;  // a measured segment's dates come from its posterior
  x.rate_cycles_per_s = rate;
  x.mean_factor = factor;
  x.last_utime = s.last_utime;
  return x;
}
}  // namespace

Dates Forecaster::limit_dates(const PlanSegment& s, const Traffic& t, double limit_mm) const {
  if (!s.has_state) return {};  // no traffic counted yet: no date
  runtime::Segment x = scratch_of(s, load_factor(s, t), s.rate_cycles_per_s * t.rate_factor, limit_mm);
  return dates(engine(s), x);
}

Dates Forecaster::limit_dates_after_tamping(const PlanSegment& s, std::int64_t since, const Traffic& t) const {
  if (!s.has_state) return {};
  runtime::Segment x = scratch_of(s, load_factor(s, t), s.rate_cycles_per_s * t.rate_factor, 0.0);
  x.settlement_mm = {0.0, 0.0, 0.0};
  x.last_utime = since;
  return dates(engine(s), x);
}

std::array<double, 3> Forecaster::settlement_at(const PlanSegment& s, std::int64_t when, const Traffic& t) const {
  return settlement_at(s, when, t, s.last_utime, s.state_mm);
}

std::array<double, 3> Forecaster::settlement_at(const PlanSegment& s, std::int64_t when, const Traffic& t,
                                                std::int64_t since, const std::array<double, 3>& from) const {
  const double dt = 1e-6 * static_cast<double>(std::max<std::int64_t>(0, when - since));
  const double cycles = s.rate_cycles_per_s * t.rate_factor * dt;
  const double F = load_factor(s, t);
  // The curves and the band the runtime predicts with: the calibration's, or the P50 curve
  // scaled by a measured segment's theta quantiles.
  const std::array<laws::Law, 3> curves = engine(s).curves(s.posterior);
  const std::array<double, 3> start = runtime::Engine::band(from, s.posterior);
  std::array<double, 3> out{};
  for (std::size_t b = 0; b < 3; ++b) out[b] = runtime::Engine::harden(curves[b], start[b], F, cycles);
  return out;
}

double axles_per_day(const PlanSegment& s, const runtime::Settings& set) {
  return s.rate_cycles_per_s / set.cycles_per_axle * kDay_s;
}

double mean_axle_t(const PlanSegment& s, const runtime::Settings& set, double load_exponent) {
  double w = 0.0, wa = 0.0;
  for (const Bin& b : s.bins) {
    w += static_cast<double>(b.axles);
    wa += static_cast<double>(b.axles) * b.axle_t;
  }
  if (w > 0.0) return wa / w;
  if (!(s.mean_factor > 0.0) || !(load_exponent > 0.0)) return set.reference_axle_t;
  return set.reference_axle_t * std::pow(s.mean_factor, 1.0 / load_exponent);
}

double mgt_per_year(const PlanSegment& s, const runtime::Settings& set, double load_exponent) {
  // Axles per year x tonnes per axle, in millions of gross tonnes.
  return axles_per_day(s, set) * 365.25 * mean_axle_t(s, set, load_exponent) * 1e-6;
}

double dynamic_factor(double speed_kmh) {
  const double v = std::min(std::max(speed_kmh, 0.0), 200.0);
  const double eta = v <= 60.0 ? 1.0 : 1.0 + (v - 60.0) / 140.0;
  return 1.0 + 3.0 * 0.2 * eta;
}

}  // namespace ts::planning
