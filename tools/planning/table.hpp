// Query results as rows of named columns, written as an aligned text table (people), CSV
// (RFC 4180) or JSON (an array of objects; numbers as numbers, empty cells as null).
// Table cells round numbers to the column's significant digits; CSV and JSON keep 10.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace ts::planning {

enum class Format { Table, Csv, Json };

struct Cell {
  std::string text;
  double number = 0.0;
  bool is_number = false;
  bool empty = false;
};

struct Column {
  std::string name;
  int digits = 3;  // significant digits in the text table (0: integer)
};

class Table {
 public:
  explicit Table(std::vector<Column> columns) : columns_(std::move(columns)) {}
  Table& row() {
    rows_.emplace_back();
    rows_.back().reserve(columns_.size());
    return *this;
  }
  Table& add(const std::string& text);
  Table& add(double number);
  Table& add_int(std::int64_t number);
  Table& add_empty();
  std::size_t size() const { return rows_.size(); }
  void write(std::ostream& out, Format f) const;
  // The rows as a JSON array (for documents that hold several tables).
  void write_json_array(std::ostream& out) const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<Cell>> rows_;
};

// "12.3", "0.00123", "1.23e+06" with `digits` significant digits (trailing zeros dropped).
std::string sig(double v, int digits);
std::string json_string(const std::string& s);

}  // namespace ts::planning
