#include "calibration_factors.hpp"

#include <sqlite3.h>

#include <array>
#include <cmath>
#include <set>

#include "store.hpp"

namespace ts::runtime {
namespace {

struct Column {
  const char* name;
  const char* type;
};
constexpr std::array<Column, 9> kColumns = {{{"factor_family", "TEXT"},
                                             {"ref_deviator_kpa", "REAL"},
                                             {"ref_confining_kpa", "REAL"},
                                             {"ref_frequency_hz", "REAL"},
                                             {"confinement_exponent", "REAL"},
                                             {"frequency_exponent", "REAL"},
                                             {"ratio_exponent", "REAL"},
                                             {"failure_ratio", "REAL"},
                                             {"extrapolated", "INTEGER"}}};

std::set<std::string> columns_of(sqlite3* db) {
  std::set<std::string> have;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA table_info(calibration)", -1, &st, nullptr) != SQLITE_OK) return have;
  while (sqlite3_step(st) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(st, 1);
    if (t) have.insert(reinterpret_cast<const char*>(t));
  }
  sqlite3_finalize(st);
  return have;
}

[[noreturn]] void fail(sqlite3* db, const std::string& path, const std::string& what) {
  throw StoreError(path + ": " + what + ": " + sqlite3_errmsg(db));
}

}  // namespace

void add_calibration_factor_columns(sqlite3* db, const std::string& path) {
  const std::set<std::string> have = columns_of(db);
  for (const Column& c : kColumns) {
    if (have.count(c.name)) continue;
    const std::string sql = std::string("ALTER TABLE calibration ADD COLUMN ") + c.name + " " + c.type;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) fail(db, path, "adding column " + std::string(c.name));
  }
}

void write_calibration_factors(sqlite3* db, const std::string& path, std::int64_t id, const laws::FactorModel& f,
                               bool extrapolated) {
  sqlite3_stmt* st = nullptr;
  const char* sql =
      "UPDATE calibration SET factor_family=?, ref_deviator_kpa=?, ref_confining_kpa=?, ref_frequency_hz=?, "
      "confinement_exponent=?, frequency_exponent=?, ratio_exponent=?, failure_ratio=?, extrapolated=? WHERE calibration_id=?";
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) fail(db, path, "preparing the factor update");
  sqlite3_bind_text(st, 1, laws::kind_name(f.kind), -1, SQLITE_STATIC);
  sqlite3_bind_double(st, 2, f.ref_deviator_pa / 1e3);
  sqlite3_bind_double(st, 3, f.ref_confining_pa / 1e3);
  sqlite3_bind_double(st, 4, f.ref_frequency_hz);
  sqlite3_bind_double(st, 5, f.k);
  sqlite3_bind_double(st, 6, f.j);
  if (f.kind == laws::FactorModel::Kind::StressRatio) {
    sqlite3_bind_double(st, 7, f.m);
    sqlite3_bind_double(st, 8, f.M);
  } else {
    sqlite3_bind_null(st, 7);
    sqlite3_bind_null(st, 8);
  }
  sqlite3_bind_int(st, 9, extrapolated ? 1 : 0);
  sqlite3_bind_int64(st, 10, id);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE || sqlite3_changes(db) != 1) fail(db, path, "writing the factors of calibration " + std::to_string(id));
}

std::string read_calibration_factors(sqlite3* db, std::int64_t id, double load_exponent, laws::FactorModel& out,
                                     bool& present) {
  out = laws::FactorModel{};
  out.n = load_exponent;
  present = false;
  if (!columns_of(db).count("factor_family")) return "";
  sqlite3_stmt* st = nullptr;
  const char* sql =
      "SELECT factor_family, ref_deviator_kpa, ref_confining_kpa, ref_frequency_hz, confinement_exponent, "
      "frequency_exponent, ratio_exponent, failure_ratio FROM calibration WHERE calibration_id=?";
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) return std::string("reading the factors: ") + sqlite3_errmsg(db);
  sqlite3_bind_int64(st, 1, id);
  std::string err;
  if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL) {
    present = true;
    const std::string kind = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    auto num = [&](int c) { return sqlite3_column_type(st, c) == SQLITE_NULL ? std::nan("") : sqlite3_column_double(st, c); };
    if (!laws::parse_kind(kind, out.kind)) err = "unknown factor_family \"" + kind + "\"";
    out.ref_deviator_pa = 1e3 * num(1);
    out.ref_confining_pa = 1e3 * num(2);
    out.ref_frequency_hz = num(3);
    out.k = num(4);
    out.j = num(5);
    if (out.kind == laws::FactorModel::Kind::StressRatio) {
      out.m = num(6);
      out.M = num(7);
    }
    if (err.empty()) err = out.check();
  }
  sqlite3_finalize(st);
  return err.empty() ? "" : "factors: " + err;
}

}  // namespace ts::runtime
