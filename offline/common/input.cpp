#include "common/input.hpp"

#include <cstdio>

#include <charconv>
#include <cmath>
#include <sstream>

namespace ts::io {
namespace {

std::string render(const toml::node& n) {
  std::ostringstream s;
  if (auto v = n.as_string()) {
    s << '"' << v->get() << '"';
  } else if (auto t = n.as_table()) {
    s << "{...}";
    (void)t;
  } else if (auto a = n.as_array()) {
    s << *a;
  } else if (auto f = n.as_floating_point()) {
    char buf[32];
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, f->get());
    (void)ec;
    s << std::string_view(buf, static_cast<std::size_t>(end - buf));
  } else {
    n.visit([&](auto&& x) { s << x; });
  }
  return s.str();
}

std::optional<double> as_number(const toml::node& n) {
  if (auto f = n.as_floating_point()) return f->get();
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

}  // namespace

Table::Table(const toml::table& table, std::string path, std::string file)
    : table_(&table), path_(std::move(path)), file_(std::move(file)) {}

std::string Table::key_path(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  return path_ + "." + std::string(key);
}

const toml::node* Table::node(std::string_view key) const {
  used_.insert(std::string(key));
  return table_->get(key);
}

const toml::node& Table::required(std::string_view key) const {
  const toml::node* n = node(key);
  if (!n) {
    throw InputError(file_ + ": " + key_path(key) + ": required key is missing");
  }
  return *n;
}

bool Table::has(std::string_view key) const { return table_->contains(key); }

void Table::fail(std::string_view key, std::string_view message) const {
  const toml::node* n = table_->get(key);
  std::string where = file_ + ": " + key_path(key);
  if (n) where += " = " + render(*n);
  throw InputError(where + ": " + std::string(message));
}

double Table::number(std::string_view key) const {
  const toml::node& n = required(key);
  auto v = as_number(n);
  if (!v) fail(key, "expected a number");
  if (!std::isfinite(*v)) fail(key, "must be finite");
  return *v;
}

double Table::number_or(std::string_view key, double fallback) const {
  return has(key) ? number(key) : (used_.insert(std::string(key)), fallback);
}

std::optional<double> Table::optional_number(std::string_view key) const {
  if (!has(key)) return std::nullopt;
  return number(key);
}

std::int64_t Table::integer(std::string_view key) const {
  const toml::node& n = required(key);
  if (auto i = n.as_integer()) return i->get();
  if (auto f = n.as_floating_point()) {
    double d = f->get();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9.0e15) {
      return static_cast<std::int64_t>(d);
    }
  }
  fail(key, "expected an integer");
}

std::int64_t Table::integer_or(std::string_view key, std::int64_t fallback) const {
  return has(key) ? integer(key) : (used_.insert(std::string(key)), fallback);
}

bool Table::boolean_or(std::string_view key, bool fallback) const {
  if (!has(key)) {
    used_.insert(std::string(key));
    return fallback;
  }
  const toml::node& n = required(key);
  if (auto b = n.as_boolean()) return b->get();
  fail(key, "expected true or false");
}

std::string Table::string(std::string_view key) const {
  const toml::node& n = required(key);
  if (auto s = n.as_string()) return s->get();
  fail(key, "expected a string");
}

std::string Table::string_or(std::string_view key, std::string_view fallback) const {
  return has(key) ? string(key) : (used_.insert(std::string(key)), std::string(fallback));
}

std::vector<double> Table::numbers(std::string_view key) const {
  const toml::node& n = required(key);
  const toml::array* a = n.as_array();
  if (!a) fail(key, "expected an array of numbers");
  std::vector<double> out;
  for (const toml::node& e : *a) {
    auto v = as_number(e);
    if (!v || !std::isfinite(*v)) fail(key, "expected an array of finite numbers");
    out.push_back(*v);
  }
  return out;
}

std::size_t Table::choice(std::string_view key, std::initializer_list<std::string_view> words, std::size_t fallback) const {
  if (!has(key)) return fallback;
  const std::string v = string(key);
  std::size_t i = 0;
  std::string list;
  for (std::string_view w : words) {
    if (v == w) return i;
    list += (i == 0 ? "" : (i + 1 == words.size() ? " or " : ", ")) + std::string(w);
    ++i;
  }
  fail(key, "expected " + list);
}

// An array of one TOML type: each element converted by get (an optional), else fail with
// "expected an array of <what>".
template <class T, class Get>
std::vector<T> array_of(const Table& t, const toml::node& n, std::string_view key, const char* what, Get get) {
  const toml::array* a = n.as_array();
  if (!a) t.fail(key, std::string("expected an array of ") + what);
  std::vector<T> out;
  for (const toml::node& e : *a) {
    auto v = get(e);
    if (!v) t.fail(key, std::string("expected an array of ") + what);
    out.push_back(*v);
  }
  return out;
}

std::vector<std::string> Table::strings(std::string_view key) const {
  return array_of<std::string>(*this, required(key), key, "strings", [](const toml::node& e) {
    const auto* v = e.as_string();
    return v ? std::optional<std::string>(v->get()) : std::nullopt;
  });
}

std::vector<std::int64_t> Table::integers(std::string_view key) const {
  return array_of<std::int64_t>(*this, required(key), key, "integers", [](const toml::node& e) {
    const auto* v = e.as_integer();
    return v ? std::optional<std::int64_t>(v->get()) : std::nullopt;
  });
}

std::array<double, 2> Table::vec2(std::string_view key) const {
  std::vector<double> v = numbers(key);
  if (v.size() != 2) fail(key, "expected two numbers [x, y]");
  return {v[0], v[1]};
}

std::array<double, 2> Table::vec2_or(std::string_view key, std::array<double, 2> fallback) const {
  return has(key) ? vec2(key) : (used_.insert(std::string(key)), fallback);
}

std::optional<double> Table::number_or_word(std::string_view key, std::string_view word,
                                            double fallback) const {
  if (!has(key)) {
    used_.insert(std::string(key));
    return fallback;
  }
  const toml::node& n = required(key);
  if (auto s = n.as_string()) {
    if (s->get() == word) return std::nullopt;
    fail(key, "expected a number or \"" + std::string(word) + "\"");
  }
  return number(key);
}

std::optional<Table> Table::table(std::string_view key) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, "expected a table [" + key_path(key) + "]");
  return Table(*t, key_path(key), file_);
}

std::vector<Table> Table::tables(std::string_view key) const {
  std::vector<Table> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of tables [[" + key_path(key) + "]]");
  std::size_t index = 0;
  for (const toml::node& e : *a) {
    const toml::table* t = e.as_table();
    std::string p = key_path(key) + "[" + std::to_string(index) + "]";
    if (!t) throw InputError(file_ + ": " + p + ": expected a table");
    out.emplace_back(*t, p, file_);
    ++index;
  }
  return out;
}

void Table::finish() const {
  for (auto&& [k, v] : *table_) {
    if (!used_.count(k.str())) {
      std::string where = path_.empty() ? std::string(k.str()) : path_ + "." + std::string(k.str());
      throw InputError(file_ + ": " + where + ": unknown key");
    }
  }
}

toml::table parse_toml_file(const std::string& file) {
  try {
    return toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << file;
    if (e.source().begin) s << ":" << e.source().begin.line << ":" << e.source().begin.column;
    s << ": " << e.description();
    throw InputError(s.str());
  }
}

std::string format_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string files_fingerprint(const std::vector<std::string>& paths) {
  if (paths.size() == 1) return file_fingerprint(paths[0]);
  std::string all;
  for (const std::string& p : paths) all += file_fingerprint(p);
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : all) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char b[32];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

std::string file_fingerprint(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  std::uint64_t h = 1469598103934665603ULL;
  if (f) {
    int c;
    while ((c = std::fgetc(f)) != EOF) {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ULL;
    }
    std::fclose(f);
  }
  char b[32];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

}  // namespace ts::io
