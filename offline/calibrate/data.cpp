#include "calibrate/data.hpp"

#include "results/results_db.hpp"

#include <cstdio>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <tuple>

namespace ts::calibrate {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  for (auto& f : out) {
    const auto b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
  }
  return out;
}

bool to_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void sort_series(Series& s) {
  std::vector<std::size_t> idx(s.n.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return s.n[a] < s.n[b]; });
  std::vector<double> n(idx.size()), y(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i) {
    n[i] = s.n[idx[i]];
    y[i] = s.y[idx[i]];
  }
  s.n = std::move(n);
  s.y = std::move(y);
}

Kind kind_of(const std::string& quantity) {
  return quantity == "breakage" || quantity == "bbi" || quantity == "broken_bond_fraction" ? Kind::Breakage
                                                                                           : Kind::Settlement;
}

}  // namespace

std::vector<Series> read_csv(const std::string& path, const ReadOptions& opt) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw DataError(path + ": empty file (expected a header line)");
  const std::vector<std::string> header = split_csv(line);
  auto col = [&](const char* name, bool required) -> int {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    if (required) throw DataError(path + ":1: missing column `" + name + "`");
    return -1;
  };
  const int c_src = col("source", true), c_s3 = col("confining_kPa", true), c_q = col("cyclic_deviator_max_kPa", true),
            c_f = col("frequency_Hz", true), c_qty = col("quantity", true), c_n = col("cycles", true),
            c_frac = col("value_fraction", false), c_mm = col("value_mm", false), c_w = col("weight", false),
            c_vci = col("vci_pct", false);
  if (c_frac < 0 && c_mm < 0) throw DataError(path + ":1: need a `value_fraction` or a `value_mm` column");
  if (!(opt.thickness_mm > 0.0) || !std::isfinite(opt.thickness_mm))
    throw DataError("thickness_mm must be a positive number (strain -> settlement)");
  using Key = std::tuple<std::string, double, double, double, std::string, std::string>;
  std::map<Key, Series> by;
  std::vector<Key> order;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    const std::vector<std::string> f = split_csv(line);
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    if (f.size() != header.size())
      throw DataError(where + std::to_string(f.size()) + " fields, header has " + std::to_string(header.size()));
    auto num = [&](int c, const char* name) {
      double v = 0.0;
      if (!to_number(f[static_cast<std::size_t>(c)], v) || !std::isfinite(v))
        throw DataError(where + "column " + name + ": \"" + f[static_cast<std::size_t>(c)] + "\" is not a finite number");
      return v;
    };
    const std::string qty = f[static_cast<std::size_t>(c_qty)];
    if (std::find(opt.quantities.begin(), opt.quantities.end(), qty) == opt.quantities.end()) continue;
    const double s3 = num(c_s3, "confining_kPa"), q = num(c_q, "cyclic_deviator_max_kPa"), fr = num(c_f, "frequency_Hz");
    const double n = num(c_n, "cycles");
    if (!(n > 0.0)) throw DataError(where + "column cycles: N = " + f[static_cast<std::size_t>(c_n)] + " (must be > 0)");
    if (!(q > 0.0) || !(s3 > 0.0) || !(fr > 0.0))
      throw DataError(where + "confining_kPa, cyclic_deviator_max_kPa and frequency_Hz must be > 0");
    double y = 0.0;
    const bool has_frac = c_frac >= 0 && !f[static_cast<std::size_t>(c_frac)].empty();
    const bool has_mm = c_mm >= 0 && !f[static_cast<std::size_t>(c_mm)].empty();
    if (has_frac == has_mm) throw DataError(where + "exactly one of value_fraction and value_mm must be given");
    const Kind kind = kind_of(qty);
    if (has_mm) {
      if (kind == Kind::Breakage) throw DataError(where + "breakage is a fraction: use value_fraction");
      y = num(c_mm, "value_mm");
    } else {
      y = num(c_frac, "value_fraction");
      if (kind == Kind::Settlement) y *= opt.thickness_mm;  // strain -> settlement of the layer
    }
    double w = 1.0;
    if (c_w >= 0 && !f[static_cast<std::size_t>(c_w)].empty()) {
      w = num(c_w, "weight");
      if (!(w > 0.0)) throw DataError(where + "column weight: must be > 0");
    }
    const std::string vci = c_vci >= 0 ? f[static_cast<std::size_t>(c_vci)] : std::string();
    const Key key{f[static_cast<std::size_t>(c_src)], s3, q, fr, vci, qty};
    auto it = by.find(key);
    if (it == by.end()) {
      Series s;
      s.origin = path;
      s.source = f[static_cast<std::size_t>(c_src)];
      s.quantity = qty;
      s.kind = kind;
      s.confining_kpa = s3;
      s.deviator_kpa = q;
      s.frequency_hz = fr;
      s.weight = w;
      if (!vci.empty()) {
        s.vci_pct = num(c_vci, "vci_pct");
        if (s.vci_pct < 0.0 || s.vci_pct > 100.0) throw DataError(where + "column vci_pct: " + vci + " is not a percentage in [0, 100]");
      }
      s.label = s.source + " s3=" + fmt(s3) + "kPa q=" + fmt(q) + "kPa f=" + fmt(fr) + "Hz" +
                (vci.empty() ? "" : " VCI=" + vci + "%") + " " + qty;
      it = by.emplace(key, std::move(s)).first;
      order.push_back(key);
    } else if (it->second.weight != w) {
      throw DataError(where + "column weight: differs from earlier rows of the same condition");
    }
    it->second.n.push_back(n);
    it->second.y.push_back(y);
  }
  std::vector<Series> out;
  for (const Key& k : order) {
    Series& s = by[k];
    sort_series(s);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<Series> read_results_db(const std::string& path, const std::vector<std::string>& runs, const std::string& campaign) {
  std::vector<results::StoredRun> stored;
  try {
    stored = results::ResultsDb::open_read(path).read_runs(runs);
  } catch (const std::runtime_error& e) {
    throw DataError(std::string(e.what()) + "; expected tables runs(run_id, deviator_kpa, confining_kpa, "
                    "frequency_hz) and cycles(run_id, cycle, settlement_mm, broken_bond_fraction)");
  }
  std::vector<Series> out;
  if (!campaign.empty()) {
    std::vector<results::StoredRun> kept;
    for (results::StoredRun& r : stored)
      if (r.run.campaign == campaign) kept.push_back(std::move(r));
    if (kept.empty()) throw DataError(path + ": --campaign " + campaign + ": no run of that campaign in table runs");
    stored = std::move(kept);
  }
  for (const results::StoredRun& r : stored) {
    // A run that ended because the ballast failed (sim: the box spread, the strain ran away, the
    // subgrade flowed) is a collapse, not a settlement law; one that ended on an error (a
    // blow-up) is not a result: neither is fitted.
    if (r.run.status == "failed" || r.run.status == "error") {
      std::fprintf(stderr, "fit: %s: run %s skipped: its status is %s (%s)\n", path.c_str(), r.run.run_id.c_str(), r.run.status.c_str(),
                   r.run.error.empty() ? "the ballast failed" : r.run.error.c_str());
      continue;
    }
    Series s, b;
    s.origin = b.origin = path;
    s.source = b.source = r.run.run_id;
    s.deviator_kpa = b.deviator_kpa = r.run.deviator_kpa;
    s.confining_kpa = b.confining_kpa = r.run.confining_kpa;
    s.frequency_hz = b.frequency_hz = r.run.frequency_hz;
    s.quantity = "settlement_mm";
    b.quantity = "broken_bond_fraction";
    b.kind = Kind::Breakage;
    s.label = "run " + r.run.run_id + " settlement_mm";
    b.label = "run " + r.run.run_id + " broken_bond_fraction";
    for (std::size_t k = 0; k < r.cycle.size(); ++k) {
      const double n = r.cycle[k];
      if (!(n > 0.0)) continue;  // the state before the first cycle is not a point of S(N)
      if (!std::isnan(r.settlement_mm[k])) {
        s.n.push_back(n);
        s.y.push_back(r.settlement_mm[k]);
      }
      if (!std::isnan(r.broken_bond_fraction[k])) {
        b.n.push_back(n);
        b.y.push_back(r.broken_bond_fraction[k]);
      }
    }
    if (!s.n.empty()) out.push_back(std::move(s));
    if (!b.n.empty()) out.push_back(std::move(b));
  }
  return out;
}

void check_series(const Series& s, int n_params, double tol) {
  const std::string who = s.origin + ": " + s.label + ": ";
  if (s.n.size() != s.y.size()) throw DataError(who + "cycles and values differ in length");
  for (std::size_t i = 0; i < s.n.size(); ++i) {
    if (!std::isfinite(s.n[i]) || !std::isfinite(s.y[i])) throw DataError(who + "a value is NaN or infinite");
    if (!(s.n[i] > 0.0)) throw DataError(who + "N = " + fmt(s.n[i]) + " (cycles must be > 0)");
  }
  std::vector<double> u = s.n;
  std::sort(u.begin(), u.end());
  const auto distinct = std::unique(u.begin(), u.end()) - u.begin();
  if (distinct < n_params + 1)
    throw DataError(who + std::to_string(distinct) + " distinct N, fewer than parameters + 1 (" +
                    std::to_string(n_params + 1) + ")");
  const auto [lo, hi] = std::minmax_element(s.y.begin(), s.y.end());
  const double range = *hi - *lo;
  if (*lo < 0.0) throw DataError(who + "negative value " + fmt(*lo) + " (settlement and breakage laws are >= 0)");
  double run_max = -1e300;
  for (std::size_t i = 0; i < s.y.size(); ++i) {
    if (s.y[i] < run_max - tol * range)
      throw DataError(who + "not monotone: " + fmt(s.y[i]) + " at N = " + fmt(s.n[i]) + " after " + fmt(run_max) +
                      " (drop more than " + fmt(100.0 * tol) + " % of the range; the laws are non-decreasing)");
    run_max = std::max(run_max, s.y[i]);
  }
}

std::vector<double> log_n_weights(const std::vector<Series>& data) {
  std::vector<double> w;
  std::size_t total = 0;
  for (const Series& s : data) total += s.n.size();
  w.reserve(total);
  for (const Series& s : data) {
    const std::size_t m = s.n.size();
    std::vector<double> ws(m, 1.0);
    if (m > 1) {
      // Points at the same N share that N's interval.
      const double span = std::log(s.n.back()) - std::log(s.n.front());
      if (span > 0.0) {
        std::size_t i = 0;
        while (i < m) {
          std::size_t j = i;
          while (j + 1 < m && s.n[j + 1] == s.n[i]) ++j;
          const double left = i > 0 ? std::log(s.n[i]) - std::log(s.n[i - 1]) : 0.0;
          const double right = j + 1 < m ? std::log(s.n[j + 1]) - std::log(s.n[i]) : 0.0;
          const double share = 0.5 * (left + right) / static_cast<double>(j - i + 1);
          for (std::size_t k = i; k <= j; ++k) ws[k] = share;
          i = j + 1;
        }
      }
    }
    const double sum = std::accumulate(ws.begin(), ws.end(), 0.0);
    for (double x : ws) w.push_back(s.weight * x / sum);
  }
  const double sum = std::accumulate(w.begin(), w.end(), 0.0);
  for (double& x : w) x *= static_cast<double>(total) / sum;
  return w;
}

}  // namespace ts::calibrate
