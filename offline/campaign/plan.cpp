#include "campaign/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <filesystem>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "common/input.hpp"

namespace ts::campaign {
namespace {

std::string json_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(ch));
      o += buf;
      continue;
    }
    o += ch;
  }
  return o;
}

// A value of a `values` array: number, integer, string or boolean.
Value value_of(const toml::node& n, const io::Table& t, const std::string& key) {
  if (auto v = n.value<std::int64_t>(); v && n.is_integer()) return *v;
  if (auto v = n.value<double>(); v && n.is_floating_point()) {
    if (!std::isfinite(*v)) t.fail(key, "values must be finite");
    return *v;
  }
  if (auto v = n.value<std::string>()) return *v;
  if (auto v = n.value<bool>()) return *v;
  t.fail(key, "values must be numbers, strings or booleans");
}

Value at_fraction(const Parameter& p, double u) {
  if (!p.range) {
    const auto k = std::min(p.values.size() - 1, static_cast<std::size_t>(u * static_cast<double>(p.values.size())));
    return p.values[k];
  }
  const double v = p.log_scale ? std::exp(std::log(p.min) + u * (std::log(p.max) - std::log(p.min))) : p.min + u * (p.max - p.min);
  if (p.integer) return static_cast<std::int64_t>(std::llround(v));
  return v;
}

// The default design of the issue that asked for campaigns: maximum cyclic stress 230-460 kPa,
// frequency 5-25 Hz, confinement 5-20 kPa.
std::vector<Parameter> default_parameters() {
  std::vector<Parameter> out;
  for (const auto& [key, lo, hi] : {std::tuple{"load.stress_max", 230e3, 460e3}, std::tuple{"load.frequency", 5.0, 25.0},
                                   std::tuple{"load.confinement", 5e3, 20e3}}) {
    Parameter p;
    p.key = key;
    p.min = lo;
    p.max = hi;
    p.range = true;
    out.push_back(p);
  }
  return out;
}

}  // namespace

std::string value_text(const Value& v) {
  if (const double* d = std::get_if<double>(&v)) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", *d);
    std::string s = buf;
    if (s.find_first_of(".en") == std::string::npos) s += ".0";
    return s;
  }
  if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (const bool* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  return "\"" + json_escape(std::get<std::string>(v)) + "\"";
}

std::vector<std::vector<double>> latin_hypercube(std::int64_t points, std::size_t dims, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };  // [0, 1), 53 bits
  const auto n = static_cast<std::size_t>(points);
  std::vector<std::vector<double>> u(n, std::vector<double>(dims));
  std::vector<std::size_t> perm(n);
  for (std::size_t d = 0; d < dims; ++d) {
    for (std::size_t i = 0; i < n; ++i) perm[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(perm[i - 1], perm[static_cast<std::size_t>(rng() % i)]);  // Fisher-Yates
    for (std::size_t i = 0; i < n; ++i) u[i][d] = (static_cast<double>(perm[i]) + uniform()) / static_cast<double>(n);
  }
  return u;
}

Plan load_plan(const std::string& file) {
  namespace fs = std::filesystem;
  const toml::table root = io::parse_toml_file(file);
  io::Table top(root, "", file);
  Plan p;
  p.file = file;
  {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    p.text = s.str();
  }
  const fs::path base = fs::path(file).parent_path();
  auto relative = [&](const std::string& s) { return fs::path(s).is_absolute() || base.empty() ? s : (base / s).string(); };
  if (!top.has("name")) top.fail("name", "missing: the campaign's name (runs.campaign, fit --campaign NAME)");
  p.name = top.string("name");
  if (p.name.empty() || p.name.size() > 64 ||
      !std::all_of(p.name.begin(), p.name.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_'; }))
    top.fail("name", "must be 1-64 letters, digits, '-' or '_' (it names run ids and a directory)");
  if (!top.has("track")) top.fail("track", "missing: the base TRACK.toml every case starts from");
  p.track = relative(top.string("track"));
  if (!fs::is_regular_file(p.track)) top.fail("track", "no such file: " + p.track);
  if (top.has("sample")) {
    p.sample = relative(top.string("sample"));
    if (!fs::is_regular_file(p.sample)) top.fail("sample", "no such file: " + p.sample);
  }
  if (top.has("seeds")) {
    if (p.sample.empty()) top.fail("seeds", "needs `sample` (the SAMPLE.toml each seed is prepared from)");
    p.seeds = top.integers("seeds");
    if (p.seeds.empty()) top.fail("seeds", "must list at least one seed");
    std::set<std::int64_t> seen;
    for (std::int64_t s : p.seeds) {
      if (s < 1) top.fail("seeds", "seeds must be >= 1");
      if (!seen.insert(s).second) top.fail("seeds", "seed " + std::to_string(s) + " is listed twice");
    }
  } else if (!p.sample.empty()) {
    p.seeds = {1, 2, 3};  // three replicates of every design point
  }
  p.keep_samples = top.boolean_or("keep_samples", false);
  if (top.has("keep_samples") && p.sample.empty()) top.fail("keep_samples", "needs `sample`");
  p.cycles = top.integer_or("cycles", 0);
  if (p.cycles < 0) top.fail("cycles", "must be >= 1 (0 or absent: the track's load.cycles)");
  p.design = top.string_or("design", "lhs");
  if (p.design != "grid" && p.design != "lhs") top.fail("design", "\"" + p.design + "\": expected \"grid\" or \"lhs\"");
  p.points = top.integer_or("points", p.points);
  if (p.points < 1 || p.points > 100000) top.fail("points", "must be in [1, 100000]");
  if (top.has("points") && p.design != "lhs") top.fail("points", "applies to design = \"lhs\" (a grid has the product of its levels)");
  const std::int64_t seed = top.integer_or("seed", 1);
  if (seed < 0) top.fail("seed", "must be >= 0");
  p.seed = static_cast<std::uint64_t>(seed);
  p.threads = static_cast<int>(top.integer_or("threads", 1));
  if (p.threads < 1 || p.threads > 256) top.fail("threads", "must be in [1, 256] (OpenMP threads per case)");
  p.checkpoint_every = top.integer_or("checkpoint_every", p.checkpoint_every);
  if (p.checkpoint_every < 1) top.fail("checkpoint_every", "must be >= 1 (cycles)");

  const std::vector<io::Table> vary = top.tables("vary");
  std::set<std::string> keys;
  for (std::size_t k = 0; k < vary.size(); ++k) {
    const io::Table& t = vary[k];
    Parameter q;
    if (!t.has("key")) t.fail("key", "missing: the TRACK.toml key to vary (\"load.stress_max\")");
    q.key = t.string("key");
    const auto dot = q.key.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == q.key.size() || q.key.find('.', dot + 1) != std::string::npos)
      t.fail("key", "\"" + q.key + "\": expected TABLE.KEY of TRACK.toml (\"load.stress_max\")");
    if (q.key == "load.cycles" && p.cycles > 0) t.fail("key", "load.cycles is set by the plan's `cycles`");
    for (const char* own : {"sample", "run_id", "campaign", "sample_seed"})
      if (q.key.substr(0, dot) == own) t.fail("key", std::string("`") + own + "` is set by the campaign for every case");
    if (!keys.insert(q.key).second) t.fail("key", "\"" + q.key + "\" is varied twice");
    const std::string scale = t.string_or("scale", "linear");
    if (scale != "linear" && scale != "log") t.fail("scale", "\"" + scale + "\": expected \"linear\" or \"log\"");
    q.log_scale = scale == "log";
    if (t.has("values")) {
      if (t.has("min") || t.has("max") || t.has("levels")) t.fail("values", "give either `values` or `min`/`max` (with `levels` for a grid)");
      const toml::array* arr = t.raw("values")->as_array();
      if (arr == nullptr || arr->empty()) t.fail("values", "must be a non-empty array");
      for (const toml::node& n : *arr) q.values.push_back(value_of(n, t, "values"));
      if (q.log_scale) t.fail("scale", "applies to min/max ranges");
    } else {
      if (!t.has("min") || !t.has("max")) t.fail("min", "missing: give `values`, or `min` and `max`");
      q.integer = t.raw("min")->is_integer() && t.raw("max")->is_integer();
      q.min = t.number("min");
      q.max = t.number("max");
      q.range = true;
      if (!std::isfinite(q.min) || !std::isfinite(q.max) || !(q.max > q.min) || !std::isfinite(q.max - q.min))
        t.fail("max", "must exceed min (finite numbers, max - min finite too)");
      if (q.log_scale && !(q.min > 0.0)) t.fail("min", "must be > 0 for scale = \"log\"");
      if (p.design == "grid") {
        const std::int64_t levels = t.integer_or("levels", 3);
        if (levels < 2 || levels > 1000) t.fail("levels", "must be in [2, 1000]");
        for (std::int64_t l = 0; l < levels; ++l)
          q.values.push_back(at_fraction(q, static_cast<double>(l) / static_cast<double>(levels - 1)));
      } else if (t.has("levels")) {
        t.fail("levels", "applies to design = \"grid\" (a hypercube has `points` strata)");
      }
    }
    t.finish();
    p.parameters.push_back(std::move(q));
  }
  top.finish();
  if (vary.empty()) {
    p.parameters = default_parameters();
    if (p.design == "grid")
      for (Parameter& q : p.parameters)
        for (int l = 0; l < 3; ++l) q.values.push_back(at_fraction(q, l / 2.0));
  }
  // Expand: design points, then each with every seed.
  std::vector<std::vector<Value>> points;
  if (p.design == "grid") {
    double size = 1.0;
    for (const Parameter& q : p.parameters) size *= static_cast<double>(q.values.size());
    if (size > 100000.0) top.fail("vary", "the grid has more than 100,000 points (the product of the levels)");
    points.emplace_back();
    for (const Parameter& q : p.parameters) {
      std::vector<std::vector<Value>> next;
      for (const auto& head : points)
        for (const Value& v : q.values) {
          next.push_back(head);
          next.back().push_back(v);
        }
      points = std::move(next);
      if (points.size() > 100000) top.fail("vary", "the grid has more than 100,000 points");
    }
  } else {
    for (const std::vector<double>& u : latin_hypercube(p.points, p.parameters.size(), p.seed)) {
      std::vector<Value> v;
      for (std::size_t d = 0; d < p.parameters.size(); ++d) v.push_back(at_fraction(p.parameters[d], u[d]));
      points.push_back(std::move(v));
    }
  }
  const std::vector<std::int64_t> seeds = p.seeds.empty() ? std::vector<std::int64_t>{0} : p.seeds;
  if (points.size() * seeds.size() > 100000) top.fail("seeds", "the campaign has more than 100,000 cases");
  const int width = points.size() * seeds.size() >= 1000 ? 5 : 3;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::int64_t s : seeds) {
      Case c;
      c.point = static_cast<std::int64_t>(i);
      c.sample_seed = s;
      c.values = points[i];
      char id[16];
      std::snprintf(id, sizeof id, "c%0*zu", width, p.cases.size() + 1);
      c.id = id;
      p.cases.push_back(std::move(c));
    }
  return p;
}

std::string run_id(const Plan& p, const Case& c) { return p.name + "." + c.id; }

std::string values_json(const Plan& p, const Case& c) {
  std::string s = "{";
  for (std::size_t k = 0; k < p.parameters.size(); ++k)
    s += (k ? ", \"" : "\"") + json_escape(p.parameters[k].key) + "\": " + value_text(c.values[k]);
  return s + "}";
}

std::string case_track_toml(const Plan& p, const Case& c, const std::string& sample_path) {
  toml::table t = io::parse_toml_file(p.track);
  auto put = [](toml::table& tbl, const std::string& key, const Value& v) {
    std::visit([&](const auto& x) { tbl.insert_or_assign(key, x); }, v);
  };
  for (std::size_t k = 0; k < p.parameters.size(); ++k) {
    const std::string& key = p.parameters[k].key;
    const auto dot = key.find('.');
    const std::string table = key.substr(0, dot), leaf = key.substr(dot + 1);
    if (!t.contains(table)) t.insert(table, toml::table{});
    toml::table* sub = t[table].as_table();
    if (sub == nullptr) throw io::InputError(p.file + ": vary key = \"" + key + "\": " + p.track + " has `" + table + "` as a value, not a table");
    put(*sub, leaf, c.values[k]);
  }
  if (p.cycles > 0) {
    if (!t.contains("load")) t.insert("load", toml::table{});
    if (toml::table* load = t["load"].as_table()) load->insert_or_assign("cycles", p.cycles);
  }
  t.insert_or_assign("sample", sample_path);
  t.insert_or_assign("run_id", run_id(p, c));
  t.insert_or_assign("campaign", p.name);
  t.insert_or_assign("sample_seed", c.sample_seed);
  std::ostringstream o;
  o << "# Case " << c.id << " of campaign " << p.name << " (design point " << c.point + 1 << ", sample seed " << c.sample_seed
    << "): " << values_json(p, c) << "\n# Written by tracksettle-offline campaign from " << std::filesystem::path(p.track).filename().string() << ".\n";
  o << t << "\n";
  return o.str();
}

}  // namespace ts::campaign
