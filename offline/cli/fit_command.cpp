#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/campaign.hpp"
#include "calibrate/report.hpp"
#include "cli/commands.hpp"
#include "common/input.hpp"
#include "store.hpp"

namespace ts::cli {

Runner add_fit_command(CLI::App& app) {
  auto o = std::make_shared<calibrate::CampaignOptions>();
  struct Extra {
    std::string out, store;
    bool quiet = false;
  };
  auto x = std::make_shared<Extra>();
  CLI::App* sub = app.add_subcommand(
      "fit", "Fit settlement-vs-cycles and breakage laws to lab curves and model results; store the calibration");
  sub->add_option("--data", o->csv_files, "calibration_data CSV file(s)")->check(CLI::ExistingFile);
  sub->add_option("--db", o->db, "Results database of the coupled model (tables runs, cycles)")->check(CLI::ExistingFile);
  sub->add_option("--runs", o->runs, "Runs of --db to use (default: all)");
  sub->add_option("--campaign", o->campaign_name, "Only the runs of this campaign in --db (tracksettle-offline campaign)")
      ->needs("--db");
  sub->add_option("--law", o->law, "Settlement law: auto (lowest AIC), log, power, sato, hyperbolic")->capture_default_str();
  sub->add_option("--breakage", o->breakage, "Breakage law: auto, hyperbolic, log, none")->capture_default_str();
  sub->add_option("--out", x->out, "Output directory (record.json, summary.txt, CSVs, SVG plots)")->required();
  sub->add_option("--store", x->store, "Runtime SQLite database: append the calibration to table `calibration`");
  sub->add_option("--exclude", o->exclude, "Leave out conditions whose label contains this text (repeatable)");
  // CLI11's PositiveNumber prints the whole double range in its message; this says it plainly.
  const CLI::Validator positive(
      [](std::string& v) { return std::strtod(v.c_str(), nullptr) > 0.0 ? std::string() : std::string("must be > 0"); }, "> 0");
  sub->add_option("--thickness-mm", o->read.thickness_mm, "Layer thickness turning strain into settlement")
      ->check(positive)
      ->capture_default_str();
  sub->add_option("--quantity", o->read.quantities, "Settlement quantities to read (axial_strain, settlement_mm, ...)")
      ->capture_default_str();
  sub->add_option("--ref-deviator-kpa", o->fit.ref.deviator_kpa, "Reference cyclic deviator stress (runtime's q_ref)")
      ->check(positive)
      ->capture_default_str();
  sub->add_option("--ref-confining-kpa", o->fit.ref.confining_kpa, "Reference confinement")
      ->check(positive)
      ->capture_default_str();
  sub->add_option("--ref-frequency-hz", o->fit.ref.frequency_hz, "Reference loading frequency")
      ->check(positive)
      ->capture_default_str();
  sub->add_option("--load-exponent", o->fit.load_exponent, "Load exponent n when the data hold one load level")
      ->check(CLI::Range(0.0, 6.0))
      ->capture_default_str();
  sub->add_flag("!--no-factors", o->fit.fit_exponents, "Fit no condition exponents (n fixed, k = j = 0)");
  const std::map<std::string, calibrate::Global> globals = {
      {"direct", calibrate::Global::DirectL}, {"crs2", calibrate::Global::Crs2}, {"none", calibrate::Global::None}};
  const std::map<std::string, calibrate::Local> locals = {{"lbfgs", calibrate::Local::Lbfgs}, {"bobyqa", calibrate::Local::Bobyqa}};
  sub->add_option("--global", o->fit.global, "Global stage: direct (DIRECT-L), crs2 (CRS2, seeded), none")
      ->transform(CLI::CheckedTransformer(globals))
      ->default_str("direct");
  sub->add_option("--local", o->fit.local, "Local stage: lbfgs (analytic gradient) or bobyqa")
      ->transform(CLI::CheckedTransformer(locals))
      ->default_str("lbfgs");
  sub->add_option("--seed", o->fit.seed, "Seed of CRS2 and of the bootstrap")->capture_default_str();
  sub->add_option("--bootstrap", o->bootstrap, "Bootstrap replicates for the P10/P90 bands (0 = none)")->capture_default_str();
  sub->add_option("--limit-mm", o->limit_mm, "Settlement limit for the cycles-to-limit percentiles")->capture_default_str();
  sub->add_option("--monotone-tolerance", o->monotone_tolerance,
                  "Largest drop below the running maximum, as a fraction of a curve's range")
      ->capture_default_str();
  sub->add_flag("!--no-per-condition", o->per_condition, "Skip fitting each condition on its own");
  sub->add_option("--factors", o->factors,
                  "Condition factors: auto (both, lowest AIC), power ((q/q_ref)^n (s3/s3_ref)^k (f/f_ref)^j), "
                  "stress-ratio (proximity to a Mohr-Coulomb failure line in q/s3')")
      ->check(CLI::IsMember({"auto", "power", "stress-ratio"}))
      ->capture_default_str();
  sub->add_option("--friction-angle-deg", o->fit.friction_angle_deg,
                  "Stress-ratio factors: fix the failure line at this friction angle (default: fitted)")
      ->check(CLI::Range(1.0, 89.0));
  sub->add_flag("--include-collapse", o->include_collapse, "Fit series that collapsed (reached the failure strain) too");
  sub->add_option("--failure-strain", o->regime.failure_strain, "Strain at which a test counts as collapsed")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  sub->add_option("--shakedown-rate", o->regime.shakedown_rate,
                  "Shakedown when the last log-cycle adds less than this fraction of the final strain")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_flag("--allow-extrapolation", o->allow_extrapolation,
                "Let --store keep a reference outside the data's range (recorded in the row)");
  sub->add_flag("!--no-jackknife", o->jackknife, "Skip the leave-one-condition-out intervals");
  sub->add_flag("--holdout", o->holdout, "Held-out checks (leave one condition / stress level out), holdout.csv");
  sub->add_flag("--quiet", x->quiet, "No progress output");
  return [sub, o, x]() -> int {
    if (!sub->parsed()) return -1;
    o->thickness_given = sub->count("--thickness-mm") > 0;
    calibrate::Campaign c;
    try {
      c = calibrate::run_campaign(*o, [&](const std::string& line) {
        if (!x->quiet) std::fprintf(stderr, "%s\n", line.c_str());
      });
    } catch (const calibrate::DataError& e) {
      throw io::InputError(e.what());
    }
    calibrate::write_outputs(c, x->out);
    std::fputs(calibrate::summary_table(c).c_str(), stdout);
    if (c.replicate_conditions > 0)
      std::printf("replicates: %zu condition(s) with several series (sample seeds); seed-to-seed spread of the last settlement "
                  "%.3g %% (mean s.d./mean); %s\n",
                  c.replicate_conditions, 100.0 * c.replicate_spread,
                  c.bands.by_condition ? "it is inside the P10/P90 bands (each series is a block of the bootstrap)"
                                       : "NOT in the bands: fewer than 5 series, so the bootstrap resamples residuals within each series");
    if (!x->store.empty()) {
      std::int64_t id = 0;
      try {
        id = calibrate::store_calibration(c, x->store);
      } catch (const runtime::StoreError& e) {
        throw io::InputError(std::string("--store: ") + e.what());
      } catch (const calibrate::DataError& e) {
        throw io::InputError(std::string("--store ") + e.what());
      }
      std::printf("stored calibration %lld in %s\n", static_cast<long long>(id), x->store.c_str());
    }
    std::printf("fit: %.2f s; outputs in %s\n", c.seconds, x->out.c_str());
    return 0;
  };
}

}  // namespace ts::cli
