// Query results as rows of named columns, written as an aligned text table (people), CSV
// (RFC 4180) or JSON (an array of objects; numbers as numbers, empty cells as null).
// Table cells round numbers to the column's significant digits; CSV and JSON keep 10.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace ts::planning {

enum class Format { Table, Csv, Json };

// Texts live in the table's arena (one string), so 100,000 rows cost no allocation per cell.
struct Cell {
  enum Kind : std::uint8_t { Text, Number, Integer, Empty };
  double number = 0.0;
  std::uint32_t at = 0, size = 0;  // text in the arena (Text, Integer)
  Kind kind = Empty;
};

struct Column {
  std::string name;
  int digits = 3;  // significant digits in the text table (0: integer)
};

class Table {
 public:
  explicit Table(std::vector<Column> columns) : columns_(std::move(columns)) {}
  Table& row() {
    ++n_rows_;
    return *this;
  }
  Table& add(const std::string& text);
  Table& add(double number);
  Table& add_int(std::int64_t number);
  Table& add_empty();
  std::size_t size() const { return n_rows_; }
  void reserve(std::size_t rows) {
    cells_.reserve(rows * columns_.size());
    arena_.reserve(rows * columns_.size() * 8);  // ids, dates: a few text cells of ~10-20 chars a row
  }
  void write(std::ostream& out, Format f) const;
  // The rows as a JSON array (for documents that hold several tables).
  void write_json_array(std::ostream& out) const;

 private:
  std::vector<Column> columns_;
  std::vector<Cell> cells_;  // row-major, columns_.size() a row
  std::string arena_;
  std::size_t n_rows_ = 0;
  Table& push(Cell::Kind k, double v, std::string_view text);
  std::string_view text(const Cell& c) const { return std::string_view(arena_).substr(c.at, c.size); }
  const Cell& at(std::size_t r, std::size_t c) const { return cells_[r * columns_.size() + c]; }
};

// "12.3", "0.00123", "1.23e+06" with `digits` significant digits (trailing zeros dropped).
std::string sig(double v, int digits);
std::string json_string(const std::string& s);

}  // namespace ts::planning
