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

namespace ts::calibrate {

struct CampaignOptions {
  std::vector<std::string> csv_files;
  std::string db;                      // results database of the coupled model (optional)
  std::vector<std::string> runs;       // runs in it (empty = all)
  std::string law = "auto";            // auto | log | power | sato | hyperbolic
  std::string breakage = "auto";       // auto | hyperbolic | log | none
  ReadOptions read;
  FitOptions fit;                      // reference, fixed load exponent, global stage, seed
  std::vector<std::string> exclude;    // leave out conditions whose label contains any of these
  int bootstrap = 200;
  double limit_mm = 25.0;              // settlement limit for N(S_limit)
  double monotone_tolerance = 0.05;
  double n_max = 0.0;                  // right end of the band grid; 0 = max(1e6, data)
  bool per_condition = true;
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
  std::string created_utc, code_version;
  double seconds = 0.0;
  const Fit& best() const { return fits[chosen]; }
};

// Throws DataError for bad data or options (the caller exits 2).
Campaign run_campaign(const CampaignOptions& opt, const std::function<void(const std::string&)>& log);

// The family named on the command line ("log", ...), or throws DataError.
laws::Family settlement_family(const std::string& name);

}  // namespace ts::calibrate
