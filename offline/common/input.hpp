// Strict reading of TOML input files: every key is checked, every error names the file, the
// key path and the offending value, e.g. `scene.toml: disc[3].r = -0.003: radius must be > 0`.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace ts::io {

// An error in a user's input (file, key or value). Programs exit with code 2 on it.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitUsage = 2;

// A view of one TOML table that remembers which keys were read, so that finish() can reject
// unknown keys (a typo must never be silently ignored).
class Table {
 public:
  Table(const toml::table& table, std::string path, std::string file);

  bool has(std::string_view key) const;

  double number(std::string_view key) const;
  double number_or(std::string_view key, double fallback) const;
  std::optional<double> optional_number(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;
  std::int64_t integer_or(std::string_view key, std::int64_t fallback) const;
  bool boolean_or(std::string_view key, bool fallback) const;
  std::string string(std::string_view key) const;
  std::string string_or(std::string_view key, std::string_view fallback) const;
  std::array<double, 2> vec2(std::string_view key) const;
  std::array<double, 2> vec2_or(std::string_view key, std::array<double, 2> fallback) const;
  std::vector<double> numbers(std::string_view key) const;
  std::vector<std::int64_t> integers(std::string_view key) const;
  std::vector<std::string> strings(std::string_view key) const;
  // One of a fixed set of words: its index in `words`; `fallback` when the key is absent.
  // Anything else fails with "expected a, b or c".
  std::size_t choice(std::string_view key, std::initializer_list<std::string_view> words, std::size_t fallback) const;
  // A number or the literal string `word` (e.g. dt = "auto"); nullopt means the word.
  std::optional<double> number_or_word(std::string_view key, std::string_view word,
                                       double fallback) const;

  // The node itself, of any type (nullptr when absent), marked as read: for values whose type
  // the caller decides (an array of numbers, strings or booleans).
  const toml::node* raw(std::string_view key) const { return node(key); }

  std::optional<Table> table(std::string_view key) const;
  std::vector<Table> tables(std::string_view key) const;  // array of tables, may be empty

  // Throws InputError naming the key path, its value and the message.
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;
  // Throws if any key of this table was never read.
  void finish() const;

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  std::string key_path(std::string_view key) const;

 private:
  const toml::node* node(std::string_view key) const;
  const toml::node& required(std::string_view key) const;

  const toml::table* table_;
  std::string path_;
  std::string file_;
  mutable std::set<std::string, std::less<>> used_;
};

// A number for messages people read: 6 significant digits (3e-06, 0.000314, 4.2e+05), never
// the fixed 6 decimals of std::to_string that turn 3.2e-6 into 0.000003.
std::string format_number(double v);

// 64-bit FNV-1a of a file's bytes, as 16 hex digits: identifies the scene or case a checkpoint
// was written for.
std::string file_fingerprint(const std::string& path);
// The same hash of several files together (a run's inputs: its scene or case and the history
// files it reads), 16 hex digits.
std::string files_fingerprint(const std::vector<std::string>& paths);

// Parses a TOML file; syntax errors become InputError with file, line and column.
toml::table parse_toml_file(const std::string& file);

}  // namespace ts::io
