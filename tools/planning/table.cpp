#include "table.hpp"

#include <cmath>
#include <algorithm>
#include <cstdio>

namespace ts::planning {

Table& Table::add(const std::string& text) {
  rows_.back().push_back({text, 0.0, false, false});
  return *this;
}
Table& Table::add(double number) {
  if (!std::isfinite(number)) return add_empty();
  rows_.back().push_back({{}, number, true, false});
  return *this;
}
Table& Table::add_int(std::int64_t number) {
  rows_.back().push_back({std::to_string(number), static_cast<double>(number), true, false});
  return *this;
}
Table& Table::add_empty() {
  rows_.back().push_back({{}, 0.0, false, true});
  return *this;
}

std::string sig(double v, int digits) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  if (digits <= 0) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  const double a = std::fabs(v);
  if (a != 0.0 && (a >= 1e7 || a < 1e-4)) {
    std::snprintf(buf, sizeof buf, "%.*e", digits - 1, v);
    return buf;
  }
  // Decimals so that `digits` significant ones show, none beyond the units for large values.
  const int mag = a == 0.0 ? 0 : static_cast<int>(std::floor(std::log10(a)));
  const int decimals = std::max(0, digits - 1 - mag);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned char>(ch));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

namespace {

std::string exact(const Cell& c) {
  if (!c.text.empty()) return c.text;  // integers keep their digits
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", c.number);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

void Table::write_json_array(std::ostream& out) const {
  out << "[";
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    out << (r ? ",\n " : "\n ") << "{";
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const Cell& x = rows_[r][c];
      out << (c ? ", " : "") << json_string(columns_[c].name) << ": ";
      if (x.empty) out << "null";
      else if (x.is_number) out << exact(x);
      else out << json_string(x.text);
    }
    out << "}";
  }
  out << (rows_.empty() ? "]" : "\n]");
}

void Table::write(std::ostream& out, Format f) const {
  if (f == Format::Json) {
    write_json_array(out);
    out << "\n";
    return;
  }
  if (f == Format::Csv) {
    for (std::size_t c = 0; c < columns_.size(); ++c) out << (c ? "," : "") << csv_field(columns_[c].name);
    out << "\n";
    for (const auto& r : rows_) {
      for (std::size_t c = 0; c < columns_.size(); ++c) {
        out << (c ? "," : "") << (r[c].empty ? "" : r[c].is_number ? exact(r[c]) : csv_field(r[c].text));
      }
      out << "\n";
    }
    return;
  }
  std::vector<std::vector<std::string>> text(rows_.size());
  std::vector<std::size_t> width(columns_.size());
  for (std::size_t c = 0; c < columns_.size(); ++c) width[c] = columns_[c].name.size();
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const Cell& x = rows_[r][c];
      text[r].push_back(x.empty ? "-" : !x.is_number ? x.text : !x.text.empty() ? x.text : sig(x.number, columns_[c].digits));
      width[c] = std::max(width[c], text[r].back().size());
    }
  }
  auto line = [&](auto cell, auto numeric) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const std::string s = cell(c);
      const std::string pad(width[c] - s.size(), ' ');
      out << (c ? "  " : "") << (numeric(c) ? pad + s : s + (c + 1 < columns_.size() ? pad : ""));
    }
    out << "\n";
  };
  line([&](std::size_t c) { return columns_[c].name; }, [&](std::size_t) { return false; });
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    line([&](std::size_t c) { return text[r][c]; }, [&](std::size_t c) { return rows_[r][c].is_number; });
  }
}

}  // namespace ts::planning
