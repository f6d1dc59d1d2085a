// The whole condition-factor model of a calibration in its row of the `calibration` table: an
// additive, idempotent schema addition (no schema version of its own, so it composes with the
// Store's migrations): the columns
//   factor_family TEXT            'power' | 'stress-ratio' (NULL: a row written before them)
//   ref_deviator_kpa REAL, ref_confining_kpa REAL, ref_frequency_hz REAL   reference condition
//   confinement_exponent REAL     k (power family)
//   frequency_exponent REAL       j (both families)
//   ratio_exponent REAL, failure_ratio REAL                                m, M (stress ratio)
//   extrapolated INTEGER          1: stored with the reference outside the data (--allow-extrapolation)
// are added where missing (ALTER TABLE ADD COLUMN; existing rows read NULL). The load exponent
// n stays in the existing `load_exponent` column. A row with NULL factor_family is the power
// family with k = j = 0, as before.
#pragma once

#include <cstdint>
#include <string>

#include "laws/factors.hpp"

struct sqlite3;

namespace ts::runtime {

// Adds the missing columns. Throws StoreError naming `path`.
void add_calibration_factor_columns(sqlite3* db, const std::string& path);
// Writes the factor columns of row `id` (after add_calibration_factor_columns, in the caller's
// transaction). Throws StoreError.
void write_calibration_factors(sqlite3* db, const std::string& path, std::int64_t id, const laws::FactorModel& f,
                               bool extrapolated);
// Reads them for row `id` into `out` (out.n = load_exponent); `present` false for a row or a
// table without them (then `out` is the power family, k = j = 0). Returns an error text for a
// row whose factors are unusable, else empty.
std::string read_calibration_factors(sqlite3* db, std::int64_t id, double load_exponent, laws::FactorModel& out,
                                     bool& present);

}  // namespace ts::runtime
