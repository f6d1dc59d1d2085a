// What a calibration leaves behind: the record (JSON, and a row of the runtime's `calibration`
// table), plots (SVG, log-N axis), a summary table ranked by AIC, and CSVs of the fits, bands and
// data.
#pragma once

#include <cstdint>
#include <string>

#include "calibrate/campaign.hpp"

namespace ts::calibrate {

// The calibration record as JSON (self-describing; see offline/calibrate/README.md).
std::string record_json(const Campaign& c);
// Fixed-width text: every family jointly, ranked by AIC, and the per-condition fits.
std::string summary_table(const Campaign& c);
// A one-page HTML report (tables of the ranking, parameters and conditions, the two plots).
std::string report_html(const Campaign& c);
// Writes record.json, summary.txt, report.html, fits.csv, per_condition.csv, bands.csv, data.csv,
// fit.svg (reference curve, band, data scaled to the reference) and conditions.svg (each
// condition's data and model curve) into `dir` (created). Throws std::runtime_error.
void write_outputs(const Campaign& c, const std::string& dir);
// Appends the record to the runtime database's `calibration` table (creating the schema if the
// file is new) in one transaction; returns the new calibration_id. Nothing stored is changed.
// The stored laws are in millimetres at the reference condition.
// Refuses (DataError, before the database is opened) a reference outside the data's hull unless
// options.allow_extrapolation.
std::int64_t store_calibration(const Campaign& c, const std::string& db_path);
// The refusal message store_calibration would throw, or empty.
std::string extrapolation_refusal(const Campaign& c, const std::string& db_path);

}  // namespace ts::calibrate
