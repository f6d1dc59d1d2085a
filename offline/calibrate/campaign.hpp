// One calibration: read the data, fit every settlement family jointly (all conditions, with
// condition factors) and each condition on its own, rank by AIC, bootstrap the chosen family's
// bands, fit breakage when there are breakage data. The fit command and the tests use this.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/data.hpp"
#include "calibrate/fit.hpp"
#include "calibrate/holdout.hpp"
#include "calibrate/hull.hpp"
#include "calibrate/regime.hpp"

namespace ts::calibrate {

struct CampaignOptions {
  std::vector<std::string> csv_files;
  std::string db;                      // results database of the coupled model (optional)
  std::vector<std::string> runs;       // runs in it (empty = all)
  std::string campaign_name;           // only the runs of this campaign (`campaign`'s runs.campaign)
  std::string law = "auto";            // auto | log | power | sato | hyperbolic
  std::string factors = "auto";        // auto | power | stress-ratio (condition factor family)
  std::string breakage = "auto";       // auto | hyperbolic | log | none
  ReadOptions read;
  bool thickness_given = false;        // --thickness-mm named: strain data reported as settlement
  FitOptions fit;                      // reference, fixed load exponent, global stage, seed
  std::vector<std::string> exclude;    // leave out conditions whose label contains any of these
  int bootstrap = 200;
  double limit_mm = 25.0;              // settlement limit for N(S_limit)
  double monotone_tolerance = 0.05;
  double n_max = 0.0;                  // right end of the band grid; 0 = max(1e6, data)
  bool per_condition = true;
  RegimeOptions regime;                // failure cut-off, shakedown rate (thickness from `read`)
  bool include_collapse = false;       // fit collapsed series too (default: left out, listed)
  bool allow_extrapolation = false;    // store a reference outside the data's hull (recorded)
  bool jackknife = true;               // leave-one-condition-out intervals
  bool holdout = false;                // held-out checks (holdout.hpp)
};

struct RegimeRow {
  std::string label;
  double confining_kpa = 0.0, deviator_kpa = 0.0, frequency_hz = 0.0;
  Classified c;
  bool fitted = true;  // false: left out (collapse, unless --include-collapse)
};

struct ConditionFits {
  std::size_t series = 0;  // index in Campaign::settlement
  std::vector<Fit> fits;  // settlement_families() order
};

struct Campaign {
  CampaignOptions options;
  std::vector<Series> settlement, breakage;  // the data fitted
  std::vector<std::string> skipped;          // conditions left out (--exclude)
  std::vector<Fit> fits;                     // every family, jointly; ranked by AIC
  std::size_t chosen = 0;                    // index in fits
  Bands bands;
  std::vector<ConditionFits> per_condition;
  std::vector<Fit> breakage_fits;            // ranked by AIC; empty when none
  std::vector<RegimeRow> regimes;            // every settlement series read, classified
  std::vector<std::string> collapse_boundary;
  DataHull hull;                             // of the settlement data fitted
  std::vector<std::string> extrapolation;    // why the reference lies outside the hull (empty: inside)
  std::vector<std::string> notes;            // factor families not fitted and why, choices made
  Holdout holdout;                           // when options.holdout
  std::string created_utc, code_version;
  double seconds = 0.0;
  // Replicates: conditions (q, s3', f) fitted with more than one series (a campaign's sample
  // seeds). Each series is a block of the bootstrap, so the seed-to-seed scatter is in the bands;
  // this measures it: the mean over those conditions of the s.d. / mean of their series' last
  // settlement (NaN: no replicates).
  std::size_t replicate_conditions = 0;
  double replicate_spread = 0.0;
  const Fit& best() const { return fits[chosen]; }
};

// Throws DataError for bad data or options (the caller exits 2).
Campaign run_campaign(const CampaignOptions& opt, const std::function<void(const std::string&)>& log);

// The family named on the command line ("log", ...), or throws DataError.
laws::Family settlement_family(const std::string& name);

}  // namespace ts::calibrate
