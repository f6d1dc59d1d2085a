#include "calibrate/report.hpp"

#include "calibrate/plots.hpp"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/csv.hpp"
#include "common/svg_plot.hpp"
#include "calibration_factors.hpp"
#include "store.hpp"

namespace ts::calibrate {
namespace {

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string jstrs(const std::vector<std::string>& v) {
  std::string o = "[";
  for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + jstr(v[i]);
  return o + "]";
}

std::string jarr(const std::vector<double>& v) {
  std::string o = "[";
  for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + jnum(v[i]);
  return o + "]";
}

std::string g3(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "-" : (v > 0 ? "inf" : "-inf");
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

const char* exponent_name(std::size_t c) {
  static const char* n[] = {"load", "confinement", "frequency"};
  return n[c];
}

std::string fit_json(const Fit& f, const std::string& indent) {
  std::ostringstream o;
  const laws::FamilyInfo& fi = laws::info(f.family);
  o << "{\n" << indent << "  \"law\": " << jstr(fi.name) << ",\n";
  o << indent << "  \"factors\": " << jstr(factors_name(f.factors)) << ",\n";
  if (f.factors == Factors::StressRatio)
    o << indent << "  \"stress_ratio\": {\"form\": \"G = [h(eta/M)/h(eta_ref/M)]^m (f/f_ref)^j, h(x) = x/(1-x), eta = q/s3'\", \"m\": "
      << jnum(f.ratio_exponent) << ", \"M_failure_ratio\": " << jnum(f.failure_ratio) << ", \"M_fitted\": "
      << (f.failure_ratio_free ? "true" : "false") << ", \"friction_angle_deg\": " << jnum(f.friction_angle_deg())
      << ", \"mohr_coulomb\": \"q_f = s3' 2 sin(phi)/(1 - sin(phi)), c = 0, triaxial compression\", \"anchor_ratio\": "
      << jnum(f.anchor_ratio) << ", \"reference_beyond_failure\": " << (f.reference_fails ? "true" : "false")
      << ", \"exponents_are\": \"local d ln G / d ln q, d ln G / d ln s3' at the reference\"},\n";
  o << indent << "  \"source\": " << jstr(fi.source) << ",\n";
  o << indent << "  \"params\": " << jstr(f.law.to_text()) << ",\n";
  o << indent << "  \"exponents\": {";
  for (std::size_t c = 0; c < 3; ++c)
    o << (c ? ", " : "") << jstr(exponent_name(c)) << ": {\"value\": " << jnum(f.exponent[c])
      << ", \"fitted\": " << (f.exponent_free[c] ? "true" : "false") << "}";
  o << "},\n" << indent << "  \"theta\": {";
  for (std::size_t j = 0; j < f.theta.size(); ++j) {
    const double h = f.t975 * f.std_error[j];
    o << (j ? ", " : "") << jstr(f.names[j]) << ": {\"value\": " << jnum(f.theta[j]) << ", \"std_error\": " << jnum(f.std_error[j])
      << ", \"ci95\": [" << jnum(f.theta[j] - h) << ", " << jnum(f.theta[j] + h) << "]";
    if (j < f.jk_std_error.size()) {
      const double hj = f.jk_t975 * f.jk_std_error[j];
      o << ", \"jackknife_std_error\": " << jnum(f.jk_std_error[j]) << ", \"jackknife_ci95\": [" << jnum(f.theta[j] - hj) << ", "
        << jnum(f.theta[j] + hj) << "]";
    }
    o << "}";
  }
  o << "},\n" << indent << "  \"intervals\": " << jstr(f.jk_std_error.empty() ? "ci95 from s^2 (J^T W J)^-1 only (" + f.jk_note + ")"
                                                 : "ci95 from s^2 (J^T W J)^-1 (assumes independent residuals); jackknife_ci95 "
                                                   "leave-one-condition-out (respects correlation within a condition)" +
                                                       (f.jk_note.empty() ? std::string() : "; " + f.jk_note));
  o << ",\n" << indent << "  \"covariance\": [";
  for (Eigen::Index i = 0; i < f.covariance.rows(); ++i) {
    o << (i ? ", " : "") << "[";
    for (Eigen::Index j = 0; j < f.covariance.cols(); ++j) o << (j ? ", " : "") << jnum(f.covariance(i, j));
    o << "]";
  }
  o << "],\n" << indent << "  \"metrics\": {\"points\": " << f.n_points << ", \"parameters\": " << f.n_params
    << ", \"wss\": " << jnum(f.wss) << ", \"rmse\": " << jnum(f.rmse) << ", \"r2\": " << jnum(f.r2) << ", \"aic\": " << jnum(f.aic)
    << ", \"aicc\": " << jnum(f.aicc) << ", \"bic\": " << jnum(f.bic) << ", \"max_abs_residual\": " << jnum(f.max_abs_residual)
    << ", \"runs_z\": " << jnum(f.runs_z) << ", \"at_bound\": " << (f.at_bound ? "true" : "false")
    << ", \"evaluations\": " << f.evaluations << "}\n"
    << indent << "}";
  return o.str();
}

std::string data_text(const Campaign& c) {
  std::string d;
  for (const std::string& f : c.options.csv_files) d += (d.empty() ? "" : ", ") + f;
  if (!c.options.db.empty())
    d += (d.empty() ? "" : ", ") + c.options.db + (c.options.campaign_name.empty() ? "" : " campaign " + c.options.campaign_name);
  return d + " (" + std::to_string(c.settlement.size()) + " settlement conditions, " +
         std::to_string(c.breakage.size()) + " breakage)";
}

}  // namespace

std::string record_json(const Campaign& c) {
  const CampaignOptions& o = c.options;
  std::ostringstream j;
  j << "{\n  \"created_utc\": " << jstr(c.created_utc) << ",\n  \"code_version\": " << jstr(c.code_version) << ",\n";
  j << "  \"units\": {\"settlement\": \"mm\", \"cycles\": \"load cycles\", \"breakage\": \"fraction\"},\n";
  j << "  \"strain_to_settlement_thickness_mm\": " << jnum(o.read.thickness_mm) << ",\n";
  j << "  \"reference\": {\"deviator_kpa\": " << jnum(o.fit.ref.deviator_kpa) << ", \"confining_kpa\": " << jnum(o.fit.ref.confining_kpa)
    << ", \"frequency_hz\": " << jnum(o.fit.ref.frequency_hz) << "},\n";
  j << "  \"weighting\": \"even in ln N within each series (trapezoid), each series summing to its weight\",\n";
  j << "  \"optimizer\": {\"global\": "
    << jstr(o.fit.global == Global::DirectL ? "GN_DIRECT_L" : o.fit.global == Global::Crs2 ? "GN_CRS2_LM" : "none")
    << ", \"local\": " << jstr(o.fit.local == Local::Lbfgs ? "LD_LBFGS (analytic gradient)" : "LN_BOBYQA") << ", \"seed\": " << o.fit.seed << "},\n";
  j << "  \"data\": {\"inputs\": " << jstr(data_text(c)) << ", \"campaign\": " << jstr(o.campaign_name) << ", \"settlement\": [";
  for (std::size_t i = 0; i < c.settlement.size(); ++i)
    j << (i ? ", " : "") << "{\"label\": " << jstr(c.settlement[i].label) << ", \"points\": " << c.settlement[i].n.size()
      << ", \"origin\": " << jstr(c.settlement[i].origin) << "}";
  j << "], \"breakage\": [";
  for (std::size_t i = 0; i < c.breakage.size(); ++i)
    j << (i ? ", " : "") << "{\"label\": " << jstr(c.breakage[i].label) << ", \"points\": " << c.breakage[i].n.size() << "}";
  j << "], \"replicates\": {\"conditions\": " << c.replicate_conditions << ", \"mean_cv_last_settlement\": " << jnum(c.replicate_spread)
    << ", \"in_bands\": " << (c.bands.by_condition ? "true" : "false")
    << ", \"note\": \"in_bands: each series is a block of the bootstrap (5 or more series), so the seed-to-seed scatter is in the P10/P90 bands\"}";
  j << ", \"excluded\": [";
  for (std::size_t i = 0; i < c.skipped.size(); ++i) j << (i ? ", " : "") << jstr(c.skipped[i]);
  j << "]},\n";
  j << "  \"extrapolation\": {\"reference_inside_data\": " << (c.extrapolation.empty() ? "true" : "false")
    << ", \"stored_despite_extrapolation\": " << (!c.extrapolation.empty() && o.allow_extrapolation ? "true" : "false")
    << ", \"allow_extrapolation_flag\": " << (o.allow_extrapolation ? "true" : "false") << ", \"reasons\": " << jstrs(c.extrapolation)
    << ",\n    \"data_range\": {\"text\": " << jstr(c.hull.describe()) << ", \"deviator_kpa\": [" << jnum(c.hull.deviator_kpa.lo)
    << ", " << jnum(c.hull.deviator_kpa.hi) << "], \"confining_kpa\": [" << jnum(c.hull.confining_kpa.lo) << ", "
    << jnum(c.hull.confining_kpa.hi) << "], \"stress_ratio\": [" << jnum(c.hull.stress_ratio.lo) << ", " << jnum(c.hull.stress_ratio.hi)
    << "], \"frequency_hz\": [" << jnum(c.hull.frequency_hz.lo) << ", " << jnum(c.hull.frequency_hz.hi) << "], \"load_hull_s3_q_kpa\": [";
  for (std::size_t i = 0; i < c.hull.load.size(); ++i)
    j << (i ? ", " : "") << "[" << jnum(std::exp(c.hull.load[i][0])) << ", " << jnum(std::exp(c.hull.load[i][1])) << "]";
  j << "]}},\n";
  j << "  \"regimes\": {\"criterion\": " << jstr("after Sun et al. (2016): collapse = strain reaches " + jnum(o.regime.failure_strain) +
                                                 "; else shakedown when the strain gained over the last log-cycle is below " +
                                                 jnum(o.regime.shakedown_rate) + " of the final strain; else ratcheting")
    << ", \"collapsed_fitted\": " << (o.include_collapse ? "true" : "false") << ", \"series\": [";
  for (std::size_t i = 0; i < c.regimes.size(); ++i) {
    const RegimeRow& r = c.regimes[i];
    j << (i ? ",\n    " : "\n    ") << "{\"label\": " << jstr(r.label) << ", \"regime\": " << jstr(regime_name(r.c.regime))
      << ", \"final_strain\": " << jnum(r.c.final_strain) << ", \"max_strain\": " << jnum(r.c.max_strain)
      << ", \"last_log_cycle_gain\": " << jnum(r.c.last_decade_gain) << ", \"n_failure\": " << jnum(r.c.n_failure)
      << ", \"fitted\": " << (r.fitted ? "true" : "false") << "}";
  }
  j << "],\n    \"collapse_boundary\": " << jstrs(c.collapse_boundary) << "},\n";
  j << "  \"fouling\": \"no VCI factor: data with vci_pct > 0 are refused\",\n";
  j << "  \"notes\": " << jstrs(c.notes) << ",\n";
  j << "  \"holdout\": [";
  for (std::size_t i = 0; i < c.holdout.summary.size(); ++i) {
    const HoldoutSummary& h = c.holdout.summary[i];
    j << (i ? ", " : "") << "{\"mode\": " << jstr(h.mode) << ", \"factors\": " << jstr(h.factors) << ", \"series\": " << h.series
      << ", \"median_final_error\": " << jnum(h.median_error) << ", \"median_final_error_pooled\": " << jnum(h.median_pooled_error)
      << ", \"note\": " << jstr(h.note) << "}";
  }
  j << "],\n";
  j << "  \"chosen\": " << fit_json(c.best(), "  ") << ",\n";
  j << "  \"ranking\": [";
  for (std::size_t i = 0; i < c.fits.size(); ++i) j << (i ? ",\n    " : "\n    ") << fit_json(c.fits[i], "    ");
  j << "],\n";
  const Bands& b = c.bands;
  j << "  \"bands\": {\"method\": "
    << jstr(b.replicates > 0 ? std::string(b.by_condition ? "block bootstrap by condition (whole conditions resampled, so "
                                                            "the factors' uncertainty reaches the reference curve)"
                                                          : "residual bootstrap within series") +
                                   "; each replicate scaled by (1 + rho), rho a condition's "
                                   "data-to-model ratio minus 1 (>= 3 conditions) or a point's relative residual where the "
                                   "model is >= 10 % of its top; P10/P90 laws fitted to the percentile curves"
                             : "none (no bootstrap): bands equal the best fit")
    << ", \"replicates\": " << b.replicates << ", \"redrawn\": " << b.redrawn << ", \"failed_at_reference\": " << b.failed_at_reference
    << ", \"note\": " << jstr(b.note) << ",\n    \"law_p10\": " << jstr(b.law_p10.to_text())
    << ", \"law_p50\": " << jstr(c.bands.law_p50.to_text()) << ", \"law_p90\": " << jstr(b.law_p90.to_text())
    << ",\n    \"n\": " << jarr(b.n) << ",\n    \"p10_mm\": " << jarr(b.p10) << ",\n    \"p50_mm\": " << jarr(b.p50)
    << ",\n    \"p90_mm\": " << jarr(b.p90) << ",\n    \"theta_p10\": " << jarr(b.theta_p10) << ", \"theta_p50\": " << jarr(b.theta_p50)
    << ", \"theta_p90\": " << jarr(b.theta_p90) << ",\n    \"limit_mm\": " << jnum(b.limit) << ", \"cycles_to_limit\": {\"p10\": "
    << jnum(b.n_limit_p10) << ", \"p50\": " << jnum(b.n_limit_p50) << ", \"p90\": " << jnum(b.n_limit_p90)
    << "}, \"cycles_to_limit_null_means\": \"never within the law\"},\n";
  j << "  \"per_condition\": [";
  for (std::size_t i = 0; i < c.per_condition.size(); ++i) {
    const ConditionFits& cf = c.per_condition[i];
    j << (i ? ",\n    " : "\n    ") << "{\"label\": " << jstr(c.settlement[cf.series].label) << ", \"fits\": [";
    for (std::size_t k = 0; k < cf.fits.size(); ++k)
      j << (k ? ", " : "") << "{\"law\": " << jstr(laws::info(cf.fits[k].family).name) << ", \"params\": "
        << jstr(cf.fits[k].law.to_text()) << ", \"rmse\": " << jnum(cf.fits[k].rmse) << ", \"aic\": " << jnum(cf.fits[k].aic) << "}";
    j << "]}";
  }
  j << "],\n  \"breakage\": ";
  if (c.breakage_fits.empty()) {
    j << "null";
  } else {
    j << "[";
    for (std::size_t i = 0; i < c.breakage_fits.size(); ++i) j << (i ? ",\n    " : "\n    ") << fit_json(c.breakage_fits[i], "    ");
    j << "]";
  }
  j << ",\n  \"seconds\": " << jnum(c.seconds) << "\n}\n";
  return j.str();
}

std::string summary_table(const Campaign& c) {
  std::ostringstream o;
  const Display d = display_of(c);
  char line[512];
  o << "Joint fit of " << c.settlement.size() << " condition(s), reference q = " << c.options.fit.ref.deviator_kpa
    << " kPa, s3 = " << c.options.fit.ref.confining_kpa << " kPa, f = " << c.options.fit.ref.frequency_hz
    << " Hz; values in " << d.axis()
    << (d.unit == "%" ? " (the stored laws: mm of a " + g3(c.options.read.thickness_mm) + " mm layer)" : "") << "\n";
  for (const std::string& w : c.extrapolation) o << "WARNING: the reference extrapolates: " << w << "\n";
  if (!c.extrapolation.empty())
    o << "WARNING: data span " << c.hull.describe()
      << (c.options.allow_extrapolation ? "; --allow-extrapolation given (recorded)\n" : "; --store refuses this reference\n");
  std::snprintf(line, sizeof line, "%-4s %-11s %-12s %10s %10s %8s %7s %9s %9s  %s\n", "rank", "law", "factors", "AIC", "BIC", "RMSE",
                "R2", "runs z", "n_load", "parameters at the reference");
  o << line;
  for (std::size_t i = 0; i < c.fits.size(); ++i) {
    const Fit& f = c.fits[i];
    std::snprintf(line, sizeof line, "%-4zu %-11s %-12s %10.1f %10.1f %8.3g %7.3f %9.1f %9.3g  %s%s%s%s\n", i + 1,
                  laws::info(f.family).name, factors_name(f.factors), f.aic, f.bic, d.per_mm * f.rmse, f.r2, f.runs_z, f.exponent[0],
                  f.reference_fails ? "(reference beyond failure)" : law_short(f.law.scaled(d.per_mm)).c_str(), i == c.chosen ? "   <- chosen" : "",
                  f.at_bound ? " (a parameter at a bound)" : "",
                  f.factors == Factors::StressRatio ? (" M = " + g3(f.failure_ratio) + ", phi = " + g3(f.friction_angle_deg()) + " deg").c_str() : "");
    o << line;
  }
  for (const std::string& n : c.notes) o << "note: " << n << "\n";
  const Fit& b = c.best();
  if (b.factors == Factors::StressRatio)
    o << "stress-ratio factors: m = " << g3(b.ratio_exponent) << ", M = q_f/s3' = " << g3(b.failure_ratio)
      << (b.failure_ratio_free ? " (fitted)" : " (from the stated phi)") << ", Mohr-Coulomb phi = " << g3(b.friction_angle_deg())
      << " deg; local exponents at the reference: ";
  else
    o << "exponents (" << laws::info(b.family).name << "): ";
  o << "load n = " << g3(b.exponent[0]) << (b.exponent_free[0] ? " (fitted)" : " (fixed)")
    << ", confinement k = " << g3(b.exponent[1]) << (b.exponent_free[1] ? " (fitted)" : " (fixed)") << ", frequency j = "
    << g3(b.exponent[2]) << (b.exponent_free[2] ? " (fitted)" : " (fixed)") << "\n";
  o << "95 % intervals (Jacobian s^2 (J'WJ)^-1 | leave-one-condition-out jackknife; law parameters in mm"
    << (b.factors == Factors::StressRatio ? " at the anchor q/s3' = " + g3(b.anchor_ratio) : std::string(" at the reference")) << "):\n";
  for (std::size_t j = 0; j < b.theta.size(); ++j) {
    const double h = b.t975 * b.std_error[j];
    o << "  " << b.names[j] << " = " << g3(b.theta[j]) << "  [" << g3(b.theta[j] - h) << ", " << g3(b.theta[j] + h) << "]";
    if (j < b.jk_std_error.size()) {
      const double hj = b.jk_t975 * b.jk_std_error[j];
      o << "  |  [" << g3(b.theta[j] - hj) << ", " << g3(b.theta[j] + hj) << "]";
    }
    o << "\n";
  }
  if (!b.jk_note.empty()) o << "  jackknife: " << b.jk_note << "\n";
  if (!c.regimes.empty()) {
    o << "\nRegime of each test (Sun et al. 2016; collapse = strain reaches " << c.options.regime.failure_strain
      << ", shakedown = last log-cycle gains < " << 100.0 * c.options.regime.shakedown_rate << " % of the final strain):\n";
    for (const RegimeRow& r : c.regimes) {
      std::snprintf(line, sizeof line, "  %-58.58s %-10s final strain %6.3f, last log-cycle %+5.1f %%%s\n", r.label.c_str(),
                    regime_name(r.c.regime), r.c.final_strain, 100.0 * r.c.last_decade_gain, r.fitted ? "" : "  (left out of the fit)");
      o << line;
    }
    for (const std::string& l : c.collapse_boundary) o << "  collapse boundary: " << l << "\n";
  }
  if (!c.holdout.summary.empty()) {
    o << "\nHeld out (median |error| of the final value; pooled = one curve, no factors):\n";
    for (const HoldoutSummary& h : c.holdout.summary)
      o << "  leave one " << h.mode << " out, " << h.factors << " factors: " << g3(100.0 * h.median_error) << " % (pooled "
        << g3(100.0 * h.median_pooled_error) << " %) over " << h.series << " series" << (h.note.empty() ? "" : "; " + h.note) << "\n";
  }
  if (c.bands.replicates > 0) {
    o << "bands (" << c.bands.replicates << (c.bands.by_condition ? " block bootstrap replicates by condition" : " bootstrap replicates")
      << ", in " << d.unit << "): P10 " << law_short(c.bands.law_p10.scaled(d.per_mm)) << "; P90 "
      << law_short(c.bands.law_p90.scaled(d.per_mm)) << (c.bands.note.empty() ? "" : "; " + c.bands.note) << "\n";
  }
  o << "cycles to " << g3(c.bands.limit) << " mm" << (d.unit == "%" ? " (" + g3(c.bands.limit * d.per_mm) + " % strain)" : "")
    << " at the reference: P10 " << g3(c.bands.n_limit_p10) << ", P50 " << g3(c.bands.n_limit_p50) << ", P90 " << g3(c.bands.n_limit_p90)
    << " (inf = never)\n";
  if (!c.per_condition.empty()) {
    o << "\nEach condition on its own (RMSE in " << d.unit << "; best family by AIC marked *):\n";
    std::snprintf(line, sizeof line, "%-58s %10s %10s %10s %10s\n", "condition", "log", "power", "sato", "hyperbolic");
    o << line;
    for (const ConditionFits& cf : c.per_condition) {
      std::size_t bi = 0;
      for (std::size_t k = 1; k < cf.fits.size(); ++k)
        if (cf.fits[k].aic < cf.fits[bi].aic) bi = k;
      std::string row = c.settlement[cf.series].label;
      if (row.size() > 58) row = row.substr(0, 58);
      std::snprintf(line, sizeof line, "%-58s", row.c_str());
      o << line;
      for (std::size_t k = 0; k < cf.fits.size(); ++k) {
        std::snprintf(line, sizeof line, " %9.3g%s", d.per_mm * cf.fits[k].rmse, k == bi ? "*" : " ");
        o << line;
      }
      o << "\n";
    }
  }
  if (!c.breakage_fits.empty()) {
    o << "\nBreakage (ranked by AIC):\n";
    for (const Fit& f : c.breakage_fits)
      o << "  " << laws::info(f.family).name << ": " << law_short(f.law) << ", RMSE " << g3(f.rmse) << ", AIC " << g3(f.aic) << "\n";
  }
  return o.str();
}

void write_outputs(const Campaign& c, const std::string& dir) {
  std::filesystem::create_directories(dir);
  auto put = [&](const std::string& name, const std::string& text) {
    std::ofstream f(dir + "/" + name);
    if (!f || !(f << text)) throw std::runtime_error(dir + "/" + name + ": cannot write");
  };
  put("record.json", record_json(c));
  put("summary.txt", summary_table(c));
  put("report.html", report_html(c));
  {
    io::CsvWriter w(dir + "/fits.csv", "rank,law,params,n_load,k_confinement,j_frequency,aic,aicc,bic,rmse,r2,runs_z,points,parameters,chosen");
    for (std::size_t i = 0; i < c.fits.size(); ++i) {
      const Fit& f = c.fits[i];
      w << static_cast<std::int64_t>(i + 1) << laws::info(f.family).name << f.law.to_text() << f.exponent[0] << f.exponent[1]
        << f.exponent[2] << f.aic << f.aicc << f.bic << f.rmse << f.r2 << f.runs_z << f.n_points << f.n_params
        << static_cast<std::int64_t>(i == c.chosen);
      w.end_row();
    }
  }
  {
    io::CsvWriter w(dir + "/per_condition.csv", "condition,law,params,rmse_mm,aic");
    for (const ConditionFits& cf : c.per_condition)
      for (const Fit& f : cf.fits) {
        w << c.settlement[cf.series].label << laws::info(f.family).name << f.law.to_text() << f.rmse << f.aic;
        w.end_row();
      }
  }
  {
    io::CsvWriter w(dir + "/regimes.csv", "condition,regime,final_strain,max_strain,last_log_cycle_gain,n_failure,fitted");
    for (const RegimeRow& r : c.regimes) {
      w << r.label << regime_name(r.c.regime) << r.c.final_strain << r.c.max_strain << r.c.last_decade_gain << r.c.n_failure
        << static_cast<std::int64_t>(r.fitted);
      w.end_row();
    }
  }
  if (!c.holdout.rows.empty()) {
    io::CsvWriter w(dir + "/holdout.csv", "mode,factors,condition,measured_final_mm,predicted_mm,pooled_mm,error,pooled_error");
    for (const HoldoutRow& r : c.holdout.rows) {
      w << r.mode << r.factors << r.label << r.measured << r.predicted << r.pooled << r.error << r.pooled_error;
      w.end_row();
    }
  }
  {
    io::CsvWriter w(dir + "/bands.csv", "cycles,p10_mm,p50_mm,p90_mm,best_mm");
    for (std::size_t i = 0; i < c.bands.n.size(); ++i) {
      w << c.bands.n[i] << c.bands.p10[i] << c.bands.p50[i] << c.bands.p90[i] << c.best().law.value(c.bands.n[i]);
      w.end_row();
    }
  }
  {
    io::CsvWriter w(dir + "/data.csv", "condition,cycles,value,model,factor");
    for (const Series& s : c.settlement) {
      const double G = c.best().factor(s);
      for (std::size_t i = 0; i < s.n.size(); ++i) {
        w << s.label << s.n[i] << s.y[i] << c.best().predict(s, s.n[i]) << G;
        w.end_row();
      }
    }
  }
  write_plots(c, dir);
}

std::string report_html(const Campaign& c) {
  const auto esc = io::xml_escape;
  auto num = [](double v, const char* f = "%.4g") {
    char b[48];
    std::snprintf(b, sizeof b, f, v);
    return std::string(b);
  };
  const Fit& b = c.best();
  const CampaignOptions& o = c.options;
  const Display d = display_of(c);
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>tracksettle calibration</title>\n"
       "<style>body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}td.l{text-align:left}"
       "tr.chosen{background:#e8f0ff}.note{color:#555}.warn{background:#fff3cd;padding:.5em;border:1px solid #e0c060}"
       ".grid img{width:32%}</style></head><body>\n";
  h << "<h1>Calibration: " << laws::info(b.family).name << " law</h1>\n";
  h << "<p class=\"note\">" << esc(c.created_utc) << ", tracksettle " << esc(c.code_version) << ". Data: "
    << esc(data_text(c)) << ". Reference: q = " << num(o.fit.ref.deviator_kpa) << " kPa, s3 = " << num(o.fit.ref.confining_kpa)
    << " kPa, f = " << num(o.fit.ref.frequency_hz) << " Hz. Values shown in " << esc(d.axis())
    << (d.unit == "%" ? "; the stored laws are in mm of a " + num(o.read.thickness_mm) + " mm layer" : "") << ". Weights even in ln N.</p>\n";
  if (!c.extrapolation.empty()) {
    h << "<div class=\"warn\"><b>The reference extrapolates beyond the data.</b><ul>";
    for (const std::string& w : c.extrapolation) h << "<li>" << esc(w) << "</li>";
    h << "</ul>Data: " << esc(c.hull.describe()) << ". "
      << (o.allow_extrapolation ? "Stored anyway (--allow-extrapolation, recorded)." : "--store refuses this reference.") << "</div>\n";
  }
  for (const std::string& n : c.notes) h << "<p class=\"note\">" << esc(n) << "</p>\n";
  h << "<h2>Law and factor families, joint fit, ranked by AIC</h2>\n<table><tr><th>rank</th><th>law</th><th>factors</th><th>AIC</th><th>BIC</th>"
       "<th>RMSE (" << d.unit << ")</th><th>R&sup2;</th><th>runs z</th><th>n (load)</th><th>k (confinement)</th><th>j (frequency)</th>"
       "<th>stress-ratio M (&phi;)</th><th>parameters at the reference (" << d.unit << ")</th></tr>\n";
  for (std::size_t i = 0; i < c.fits.size(); ++i) {
    const Fit& f = c.fits[i];
    h << "<tr" << (i == c.chosen ? " class=\"chosen\"" : "") << "><td>" << i + 1 << "</td><td class=\"l\">"
      << laws::info(f.family).name << "</td><td class=\"l\">" << factors_name(f.factors) << "</td><td>" << num(f.aic, "%.1f") << "</td><td>" << num(f.bic, "%.1f") << "</td><td>"
      << num(d.per_mm * f.rmse, "%.3g") << "</td><td>" << num(f.r2, "%.3f") << "</td><td>" << num(f.runs_z, "%.2f") << "</td>";
    for (std::size_t k = 0; k < 3; ++k) h << "<td>" << g3(f.exponent[k]) << (f.exponent_free[k] ? "" : " (fixed)") << "</td>";
    h << "<td>" << (f.factors == Factors::StressRatio ? g3(f.failure_ratio) + " (" + g3(f.friction_angle_deg()) + "&deg;)" : "&ndash;") << "</td>";
    h << "<td class=\"l\">" << (f.reference_fails ? std::string("beyond failure at the reference") : esc(law_short(f.law.scaled(d.per_mm)))) << (f.at_bound ? " (a parameter at a bound)" : "") << "</td></tr>\n";
  }
  h << "</table>\n<h2>Chosen law: parameters</h2>\n<table><tr><th>parameter</th><th>value</th><th>std. error</th>"
       "<th>95 % interval (Jacobian)</th><th>95 % interval (jackknife by condition)</th><th>bootstrap P10</th><th>P50</th><th>P90</th></tr>\n";
  for (std::size_t j = 0; j < b.theta.size(); ++j) {
    const double hw = b.t975 * b.std_error[j];
    h << "<tr><td class=\"l\">" << esc(b.names[j]) << "</td><td>" << num(b.theta[j]) << "</td><td>" << num(b.std_error[j])
      << "</td><td>[" << num(b.theta[j] - hw) << ", " << num(b.theta[j] + hw) << "]</td><td>";
    if (j < b.jk_std_error.size())
      h << "[" << num(b.theta[j] - b.jk_t975 * b.jk_std_error[j]) << ", " << num(b.theta[j] + b.jk_t975 * b.jk_std_error[j]) << "]";
    else
      h << "&ndash;";
    h << "</td>";
    for (const auto* v : {&c.bands.theta_p10, &c.bands.theta_p50, &c.bands.theta_p90})
      h << "<td>" << (j < v->size() ? num((*v)[j]) : std::string("&ndash;")) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (!b.jk_note.empty()) h << "<p class=\"note\">Jackknife: " << esc(b.jk_note) << "</p>\n";
  h << "<p>Band laws stored for the runtime (mm at the reference): P10 <code>" << esc(c.bands.law_p10.to_text()) << "</code>, P50 <code>"
    << esc(b.law.to_text()) << "</code>, P90 <code>" << esc(c.bands.law_p90.to_text()) << "</code> (" << c.bands.replicates
    << " bootstrap replicates). Cycles to " << num(c.bands.limit) << " mm at the reference: P10 " << num(c.bands.n_limit_p10)
    << ", P50 " << num(c.bands.n_limit_p50) << ", P90 " << num(c.bands.n_limit_p90) << ".</p>\n";
  h << "<h2>Plots</h2>\n<p><img src=\"fit.svg\" alt=\"reference curve and band\"></p>\n"
       "<p><img src=\"residuals.svg\" alt=\"residuals against N\"> <img src=\"predicted.svg\" alt=\"predicted against measured\"></p>\n"
       "<h3>Each condition: data, joint model, its own fit</h3>\n<p class=\"grid\">";
  for (std::size_t i = 0; i < c.settlement.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "cond_%02zu.svg", i + 1);
    h << "<img src=\"" << name << "\" alt=\"" << esc(short_label(c.settlement[i])) << "\">";
  }
  h << "</p>\n";
  if (!c.regimes.empty()) {
    h << "<h2>Regimes (Sun et al. 2016)</h2>\n<p class=\"note\">Collapse: the strain reaches " << num(o.regime.failure_strain)
      << "; shakedown: the last log-cycle adds less than " << num(100.0 * o.regime.shakedown_rate)
      << " % of the final strain; else ratcheting. Collapsed tests are " << (o.include_collapse ? "fitted (--include-collapse)" : "left out of the fit")
      << ".</p>\n<table><tr><th>condition</th><th>regime</th><th>final strain</th><th>last log-cycle</th><th>N at failure</th><th>fitted</th></tr>\n";
    for (const RegimeRow& r : c.regimes)
      h << "<tr><td class=\"l\">" << esc(r.label) << "</td><td class=\"l\">" << regime_name(r.c.regime) << "</td><td>"
        << num(r.c.final_strain, "%.3f") << "</td><td>" << num(100.0 * r.c.last_decade_gain, "%+.1f") << " %</td><td>"
        << (r.c.n_failure > 0.0 ? g3(r.c.n_failure) : std::string("&ndash;")) << "</td><td>" << (r.fitted ? "yes" : "no") << "</td></tr>\n";
    h << "</table>\n<ul>";
    for (const std::string& l : c.collapse_boundary) h << "<li>" << esc(l) << "</li>";
    h << "</ul>\n";
  }
  if (!c.holdout.summary.empty()) {
    h << "<h2>Held-out checks</h2>\n<table><tr><th>left out</th><th>factors</th><th>series</th><th>median |error| of the final value</th>"
         "<th>pooled curve (no factors)</th></tr>\n";
    for (const HoldoutSummary& s : c.holdout.summary)
      h << "<tr><td class=\"l\">one " << esc(s.mode) << "</td><td class=\"l\">" << esc(s.factors) << "</td><td>" << s.series << "</td><td>"
        << num(100.0 * s.median_error, "%.3g") << " %</td><td>" << num(100.0 * s.median_pooled_error, "%.3g") << " %</td></tr>\n";
    h << "</table>\n";
  }
  if (!c.per_condition.empty()) {
    h << "<h2>Each condition on its own (RMSE, " << d.unit << "; best by AIC in bold)</h2>\n<table><tr><th>condition</th>";
    for (laws::Family f : settlement_families()) h << "<th>" << laws::info(f).name << "</th>";
    h << "<th>joint model RMSE</th></tr>\n";
    for (const ConditionFits& cf : c.per_condition) {
      const Series& s = c.settlement[cf.series];
      std::size_t bi = 0;
      for (std::size_t k = 1; k < cf.fits.size(); ++k)
        if (cf.fits[k].aic < cf.fits[bi].aic) bi = k;
      h << "<tr><td class=\"l\">" << esc(s.label) << "</td>";
      for (std::size_t k = 0; k < cf.fits.size(); ++k)
        h << "<td>" << (k == bi ? "<b>" : "") << num(d.per_mm * cf.fits[k].rmse, "%.3g") << (k == bi ? "</b>" : "") << "</td>";
      double ss = 0.0;
      for (std::size_t i = 0; i < s.n.size(); ++i) ss += std::pow(b.predict(s, s.n[i]) - s.y[i], 2);
      h << "<td>" << num(d.per_mm * std::sqrt(ss / static_cast<double>(s.n.size())), "%.3g") << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  if (!c.breakage_fits.empty()) {
    h << "<h2>Breakage</h2>\n<table><tr><th>law</th><th>parameters</th><th>RMSE</th><th>AIC</th></tr>\n";
    for (const Fit& f : c.breakage_fits)
      h << "<tr><td class=\"l\">" << laws::info(f.family).name << "</td><td class=\"l\">" << esc(f.law.to_text()) << "</td><td>"
        << num(f.rmse) << "</td><td>" << num(f.aic, "%.1f") << "</td></tr>\n";
    h << "</table>\n";
  }
  if (!c.skipped.empty()) {
    h << "<p class=\"note\">Left out: ";
    for (std::size_t i = 0; i < c.skipped.size(); ++i) h << (i ? "; " : "") << esc(c.skipped[i]);
    h << ".</p>\n";
  }
  h << "<p class=\"note\">Full record: <a href=\"record.json\">record.json</a>; data and model values: "
       "<a href=\"data.csv\">data.csv</a>.</p>\n</body></html>\n";
  return h.str();
}

std::string extrapolation_refusal(const Campaign& c, const std::string& db_path) {
  if (c.extrapolation.empty() || c.options.allow_extrapolation) return "";
  std::string why;
  for (const std::string& r : c.extrapolation) why += (why.empty() ? "" : "; ") + r;
  const Reference& R = c.options.fit.ref;
  char ref[160];
  std::snprintf(ref, sizeof ref, "q = %.4g kPa, s3' = %.4g kPa, f = %.4g Hz", R.deviator_kpa, R.confining_kpa, R.frequency_hz);
  return db_path + ": not stored: the reference (" + ref + ") lies outside the data the law was fitted on: " + why +
         ". The data span " + c.hull.describe() +
         ". Give a reference inside them (--ref-deviator-kpa, --ref-confining-kpa, --ref-frequency-hz) or store the "
         "extrapolation on purpose with --allow-extrapolation (it is recorded)";
}

std::int64_t store_calibration(const Campaign& c, const std::string& db_path) {
  // Refused before the database is opened, so a refused store leaves no trace (not even a file).
  const std::string refusal = extrapolation_refusal(c, db_path);
  if (!refusal.empty()) throw DataError(refusal);
  runtime::Store store(db_path);  // creates or migrates the schema the runtime reads
  sqlite3* db = store.handle();
  const std::string json = record_json(c);
  // One transaction: the row and its factor columns appear together or not at all.
  if (sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK)
    throw std::runtime_error(db_path + ": cannot begin the calibration transaction: " + sqlite3_errmsg(db));
  try {
    runtime::add_calibration_factor_columns(db, db_path);
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  sqlite3_stmt* st = nullptr;
  const char* sql =
      "INSERT INTO calibration(created_utc, law, params_p10, params_p50, params_p90, load_exponent, breakage_law, "
      "breakage_params, data, code_version, record_json) VALUES(?,?,?,?,?,?,?,?,?,?,?)";
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
    const std::string msg = sqlite3_errmsg(db);
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw std::runtime_error(db_path + ": cannot prepare the calibration insert: " + msg);
  }
  const std::string p10 = c.bands.law_p10.to_text(), p50 = c.bands.law_p50.to_text(), p90 = c.bands.law_p90.to_text();
  const std::string data = data_text(c);
  std::string blaw, bpar;
  if (!c.breakage_fits.empty()) {
    blaw = laws::info(c.breakage_fits.front().family).name;
    bpar = c.breakage_fits.front().law.to_text();
  }
  sqlite3_bind_text(st, 1, c.created_utc.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 2, laws::info(c.best().family).name, -1, SQLITE_STATIC);
  sqlite3_bind_text(st, 3, p10.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 4, p50.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 5, p90.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st, 6, c.best().exponent[0]);
  if (blaw.empty()) {
    sqlite3_bind_null(st, 7);
    sqlite3_bind_null(st, 8);
  } else {
    sqlite3_bind_text(st, 7, blaw.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 8, bpar.c_str(), -1, SQLITE_TRANSIENT);
  }
  sqlite3_bind_text(st, 9, data.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 10, c.code_version.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 11, json.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) {
    const std::string msg = sqlite3_errmsg(db);
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw std::runtime_error(db_path + ": cannot insert the calibration: " + msg);
  }
  const std::int64_t id = sqlite3_last_insert_rowid(db);
  try {
    runtime::write_calibration_factors(db, db_path, id, factor_model(c.best()), !c.extrapolation.empty());
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  if (sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
    const std::string msg = sqlite3_errmsg(db);
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw std::runtime_error(db_path + ": cannot commit the calibration: " + msg);
  }
  return id;
}

}  // namespace ts::calibrate
