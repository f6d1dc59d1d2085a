#include "line_db.hpp"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <string_view>

namespace ts::planning {

// A prepared statement that finalizes itself.
struct Stmt {
  sqlite3_stmt* st = nullptr;
  Stmt(sqlite3* db, const std::string& sql, const std::string& path) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
      throw DbError(path + ": " + sqlite3_errmsg(db) + " (reading the runtime's tables)");
    }
  }
  ~Stmt() { sqlite3_finalize(st); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool row() { return sqlite3_step(st) == SQLITE_ROW; }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(st, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double real(int c) const { return sqlite3_column_double(st, c); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(st, c); }
  bool null(int c) const { return sqlite3_column_type(st, c) == SQLITE_NULL; }
};

namespace {

// Percent-encodes what a URI filename must not carry literally.
std::string uri_path(const std::string& path) {
  std::string out;
  for (const char ch : path) {
    if (ch == '%' || ch == '?' || ch == '#') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(ch));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

}  // namespace

LineDb::LineDb(const std::string& path) : path_(path) {
  struct stat sb {};
  if (::stat(path.c_str(), &sb) != 0) throw DbError(path + ": no such database file");
  if (!S_ISREG(sb.st_mode)) throw DbError(path + ": not a regular file");
  const std::string uri = "file:" + uri_path(path) + "?mode=ro";
  if (sqlite3_open_v2(uri.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "cannot open";
    sqlite3_close(db_);
    db_ = nullptr;
    throw DbError(path + ": cannot open read-only: " + why);
  }
  sqlite3_busy_timeout(db_, 2000);
  int version = 0;
  try {
    // One read transaction for the object's life: every query of a command sees the same
    // committed state (segments, their cursors, calibrations), whatever the daemon commits
    // meanwhile. A WAL reader's snapshot blocks no writer.
    if (sqlite3_exec(db_, "BEGIN", nullptr, nullptr, nullptr) != SQLITE_OK) throw DbError(path + ": " + sqlite3_errmsg(db_));
    Stmt v(db_, "PRAGMA user_version", path_);
    if (v.row()) version = static_cast<int>(v.integer(0));
    version_ = version;
    Stmt t(db_, "SELECT COUNT(*) FROM sqlite_master WHERE type='table' AND name IN "
                "('calibration','segments','segment_state','source_cursor','maintenance')", path_);
    const bool tables = t.row() && t.integer(0) == 5;
    if (version < 1 || !tables) {
      throw DbError(path + ": not a tracksettle runtime database (no segments/segment_state/calibration tables; "
                           "create one with `tracksettle-runtime --config runtime.toml --init`)");
    }
  } catch (const DbError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    // A file that is not SQLite at all fails at the first statement.
    const std::string what = e.what();
    if (what.find("not a tracksettle") != std::string::npos) throw;
    throw DbError(path + ": not a tracksettle runtime database (" + what.substr(path.size() + 2) + ")");
  }
}

LineDb::~LineDb() {
  sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);  // ends the read transaction
  sqlite3_close(db_);
}

std::vector<PlanSegment> LineDb::segments(const Filter& f) const {
  std::string where;
  if (!f.line.empty()) where += " s.line = ?1";
  if (!f.segment_id.empty()) where += std::string(where.empty() ? "" : " AND") + " s.segment_id = ?2";
  if (!where.empty()) where = " WHERE" + where;
  std::size_t count = 0;
  {
    Stmt n(db_, "SELECT COUNT(*) FROM segments s" + where, path_);
    if (!f.line.empty()) sqlite3_bind_text(n.st, 1, f.line.c_str(), -1, SQLITE_TRANSIENT);
    if (!f.segment_id.empty()) sqlite3_bind_text(n.st, 2, f.segment_id.c_str(), -1, SQLITE_TRANSIENT);
    if (n.row()) count = static_cast<std::size_t>(n.integer(0));
  }
  const std::string sql =
      "SELECT s.segment_id, s.line, s.chainage_from_m, s.chainage_to_m, s.warning_mm, s.limit_mm, "
      "t.calibration_id, t.axles_total, t.equivalent_cycles, t.settlement_p10_mm, t.settlement_mm, "
      "t.settlement_p90_mm, t.breakage_cycles, t.rate_cycles_per_s, t.mean_factor, t.last_utime, "
      "t.last_maintenance_utime" +
      std::string(version_ >= 4 ? ", t.measurements, t.measurement_info_a, t.measurement_info_b, t.theta_p10, "
                                  "t.theta_p50, t.theta_p90, t.last_measurement_utime"
                                : "") +
      " FROM segments s LEFT JOIN segment_state t USING(segment_id)" +
      where + " ORDER BY s.line, s.chainage_from_m, s.segment_id";
  Stmt st(db_, sql, path_);
  if (!f.line.empty()) sqlite3_bind_text(st.st, 1, f.line.c_str(), -1, SQLITE_TRANSIENT);
  if (!f.segment_id.empty()) sqlite3_bind_text(st.st, 2, f.segment_id.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<PlanSegment> out;
  out.reserve(count);
  while (st.row()) {
    out.emplace_back();
    PlanSegment& s = out.back();
    s.id = st.text(0);
    s.line = st.text(1);
    s.from_m = st.real(2);
    s.to_m = st.real(3);
    s.warning_mm = st.real(4);
    s.limit_mm = st.real(5);
    s.has_state = !st.null(6);
    if (!s.has_state) continue;
    s.calibration_id = st.integer(6);
    s.axles_total = st.integer(7);
    s.equivalent_cycles = st.real(8);
    for (int b = 0; b < 3; ++b) s.state_mm[static_cast<std::size_t>(b)] = st.real(9 + b);
    s.breakage_cycles = st.real(12);
    s.rate_cycles_per_s = st.real(13);
    s.mean_factor = st.real(14);
    s.last_utime = st.integer(15);
    s.last_maintenance_utime = st.integer(16);
    if (version_ >= 4) {
      s.posterior.measurements = static_cast<std::int32_t>(st.integer(17));
      s.posterior.info_a = st.real(18);
      s.posterior.info_b = st.real(19);
      for (int q = 0; q < 3; ++q) s.posterior.theta[static_cast<std::size_t>(q)] = st.real(20 + q);
      s.last_measurement_utime = st.integer(23);
    }
    s.settlement_mm = runtime::Engine::band(s.state_mm, s.posterior);
  }
  if (f.with_bins) read_bins(f, out);
  return out;
}

void LineDb::read_bins(const Filter& f, std::vector<PlanSegment>& out) const {
  // The cursors in segment_id order, merged with the segments sorted the same way: no map
  // from ids and no allocation per segment (the bins of a segment are consecutive in the pool).
  // (source_cursor's key is (source_id, segment_id): a join on segment_id alone would scan it
  // once per segment, and a read-only reader cannot add an index.)
  std::vector<std::uint32_t> by_id(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) by_id[i] = static_cast<std::uint32_t>(i);
  std::sort(by_id.begin(), by_id.end(), [&](std::uint32_t a, std::uint32_t b) { return out[a].id < out[b].id; });
  Stmt c(db_, std::string("SELECT segment_id, n_bins, axle_load_t, axles FROM source_cursor") +
                  (f.segment_id.empty() ? "" : " WHERE segment_id = ?1") + " ORDER BY segment_id",
         path_);
  if (!f.segment_id.empty()) sqlite3_bind_text(c.st, 1, f.segment_id.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<std::pair<std::size_t, std::size_t>> spans(out.size(), {0, 0});
  pool_.clear();
  pool_.reserve(2 * out.size());
  std::size_t k = 0;
  while (c.row()) {
    const std::string_view id(reinterpret_cast<const char*>(sqlite3_column_text(c.st, 0)),
                              static_cast<std::size_t>(sqlite3_column_bytes(c.st, 0)));
    while (k < by_id.size() && out[by_id[k]].id < id) ++k;
    if (k == by_id.size()) break;
    if (out[by_id[k]].id != id) continue;  // a cursor of a segment not asked for
    auto& span = spans[by_id[k]];
    if (span.second == 0) span.first = pool_.size();
    add_bins(c, span);
  }
  for (std::size_t i = 0; i < out.size(); ++i) out[i].bins = {pool_.data() + spans[i].first, spans[i].second};
}

void LineDb::add_bins(Stmt& c, std::pair<std::size_t, std::size_t>& span) const {
  const int n = static_cast<int>(c.integer(1));
  if (n < 0 || n > runtime::kMaxBins || sqlite3_column_bytes(c.st, 2) != 4 * n || sqlite3_column_bytes(c.st, 3) != 8 * n) {
    throw DbError(path_ + ": source_cursor: corrupt bins for segment " + c.text(0));
  }
  std::array<float, runtime::kMaxBins> loads{};
  std::array<std::int64_t, runtime::kMaxBins> axles{};
  if (n > 0) {
    std::memcpy(loads.data(), sqlite3_column_blob(c.st, 2), 4 * static_cast<std::size_t>(n));
    std::memcpy(axles.data(), sqlite3_column_blob(c.st, 3), 8 * static_cast<std::size_t>(n));
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
    Bin* same = nullptr;
    for (std::size_t j = span.first; j < span.first + span.second; ++j) {
      if (pool_[j].axle_t == static_cast<double>(loads[k])) same = &pool_[j];
    }
    if (same) {
      same->axles += axles[k];
    } else {
      pool_.push_back({static_cast<double>(loads[k]), axles[k]});
      ++span.second;
    }
  }
}

std::map<std::int64_t, CalibrationInfo> LineDb::calibrations() const {
  Stmt st(db_, "SELECT calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent, "
               "breakage_law, breakage_params, data, code_version, record_json FROM calibration ORDER BY calibration_id",
          path_);
  std::map<std::int64_t, CalibrationInfo> out;
  while (st.row()) {
    CalibrationInfo c;
    c.cal.id = st.integer(0);
    c.created_utc = st.text(1);
    c.law = st.text(2);
    for (int b = 0; b < 3; ++b) c.params[b] = st.text(3 + b);
    c.cal.load_exponent = st.real(6);
    c.breakage_law = st.text(7);
    c.breakage_params = st.text(8);
    c.data = st.text(9);
    c.code_version = st.text(10);
    c.record_json = st.text(11);
    const std::string where = path_ + ": calibration " + std::to_string(c.cal.id) + ": ";
    laws::Family fam;
    if (!laws::parse_family(c.law, fam) || fam == laws::Family::BreakageHyperbolic || fam == laws::Family::BreakageLog) {
      throw DbError(where + "unknown settlement law \"" + c.law + "\"");
    }
    for (std::size_t b = 0; b < 3; ++b) {
      const std::string err = laws::Law::parse(fam, c.params[b], c.cal.settlement[b]);
      if (!err.empty()) throw DbError(where + err);
    }
    if (!(c.cal.load_exponent >= 0.0 && c.cal.load_exponent < 20.0)) throw DbError(where + "load_exponent out of range");
    if (!c.breakage_law.empty() && laws::parse_family(c.breakage_law, fam)) {
      c.cal.has_breakage = laws::Law::parse(fam, c.breakage_params, c.cal.breakage).empty();
    }
    out.emplace(c.cal.id, std::move(c));
  }
  return out;
}

std::vector<Maintenance> LineDb::maintenance(const std::string& segment_id, int limit) const {
  Stmt st(db_, "SELECT segment_id, utime, kind FROM maintenance WHERE ?1 = '' OR segment_id = ?1 "
               "ORDER BY utime DESC LIMIT ?2", path_);
  sqlite3_bind_text(st.st, 1, segment_id.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st.st, 2, limit);
  std::vector<Maintenance> out;
  while (st.row()) out.push_back({st.text(0), st.text(2), st.integer(1)});
  return out;
}

std::vector<MeasuredPoint> LineDb::measurements(const std::string& segment_id) const {
  std::vector<MeasuredPoint> out;
  if (version_ < 4) return out;
  Stmt st(db_, "SELECT segment_id, source_id, kind, utime, settlement_mm, sigma_mm, forecast_mm FROM measurement "
               "WHERE ?1 = '' OR segment_id = ?1 ORDER BY segment_id, utime", path_);
  sqlite3_bind_text(st.st, 1, segment_id.c_str(), -1, SQLITE_TRANSIENT);
  while (st.row()) out.push_back({st.text(0), st.text(1), st.text(2), st.integer(3), st.real(4), st.real(5), st.real(6)});
  return out;
}

std::int64_t LineDb::newest_utime() const {
  Stmt st(db_, "SELECT COALESCE(MAX(last_utime), 0) FROM segment_state", path_);
  return st.row() ? st.integer(0) : 0;
}

}  // namespace ts::planning
