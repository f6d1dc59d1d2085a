#include "table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ts::planning {

Table& Table::push(Cell::Kind k, double v, std::string_view t) {
  Cell c;
  c.kind = k;
  c.number = v;
  c.at = static_cast<std::uint32_t>(arena_.size());
  c.size = static_cast<std::uint32_t>(t.size());
  arena_.append(t);
  cells_.push_back(c);
  return *this;
}

Table& Table::add(const std::string& text) { return push(Cell::Text, 0.0, text); }
Table& Table::add(double number) {
  if (!std::isfinite(number)) return add_empty();
  return push(Cell::Number, number, {});
}
Table& Table::add_int(std::int64_t number) {
  char buf[24];
  const int n = std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(number));
  return push(Cell::Integer, static_cast<double>(number), std::string_view(buf, static_cast<std::size_t>(n)));
}
Table& Table::add_empty() { return push(Cell::Empty, 0.0, {}); }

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

// A number as machines read it back: 10 significant digits.
void put_exact(std::ostream& out, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.10g", v);
  out.write(buf, n);
}

void put_csv(std::ostream& out, std::string_view s) {
  if (s.find_first_of(",\"\n\r") == std::string_view::npos) {
    out << s;
    return;
  }
  out << '"';
  for (const char ch : s) {
    if (ch == '"') out << '"';
    out << ch;
  }
  out << '"';
}

}  // namespace

void Table::write_json_array(std::ostream& out) const {
  out << "[";
  const std::size_t nc = columns_.size();
  std::vector<std::string> keys;
  for (const Column& c : columns_) keys.push_back(json_string(c.name) + ": ");
  for (std::size_t r = 0; r < n_rows_; ++r) {
    out << (r ? ",\n {" : "\n {");
    for (std::size_t c = 0; c < nc; ++c) {
      const Cell& x = at(r, c);
      out << (c ? ", " : "") << keys[c];
      switch (x.kind) {
        case Cell::Empty: out << "null"; break;
        case Cell::Number: put_exact(out, x.number); break;
        case Cell::Integer: out << text(x); break;
        case Cell::Text: out << json_string(std::string(text(x))); break;
      }
    }
    out << "}";
  }
  out << (n_rows_ ? "\n]" : "]");
}

void Table::write(std::ostream& out, Format f) const {
  const std::size_t nc = columns_.size();
  if (f == Format::Json) {
    write_json_array(out);
    out << "\n";
    return;
  }
  if (f == Format::Csv) {
    for (std::size_t c = 0; c < nc; ++c) {
      if (c) out << ',';
      put_csv(out, columns_[c].name);
    }
    out << "\n";
    for (std::size_t r = 0; r < n_rows_; ++r) {
      for (std::size_t c = 0; c < nc; ++c) {
        if (c) out << ',';
        const Cell& x = at(r, c);
        if (x.kind == Cell::Number) put_exact(out, x.number);
        else if (x.kind != Cell::Empty) put_csv(out, text(x));
      }
      out << "\n";
    }
    return;
  }
  // Text table: numbers rounded to their column's digits, right-aligned.
  std::string shown;
  std::vector<std::uint32_t> ends;
  ends.reserve(cells_.size());
  std::vector<std::size_t> width(nc);
  for (std::size_t c = 0; c < nc; ++c) width[c] = columns_[c].name.size();
  for (std::size_t r = 0; r < n_rows_; ++r) {
    for (std::size_t c = 0; c < nc; ++c) {
      const Cell& x = at(r, c);
      const std::size_t before = shown.size();
      if (x.kind == Cell::Empty) shown += '-';
      else if (x.kind == Cell::Number) shown += sig(x.number, columns_[c].digits);
      else shown += text(x);
      ends.push_back(static_cast<std::uint32_t>(shown.size()));
      width[c] = std::max(width[c], shown.size() - before);
    }
  }
  const std::string spaces(*std::max_element(width.begin(), width.end()) + 2, ' ');
  auto put = [&](std::size_t c, std::string_view s, bool right) {
    const std::size_t pad = width[c] - s.size();
    if (c) out << "  ";
    if (right) out.write(spaces.data(), static_cast<std::streamsize>(pad));
    out << s;
    if (!right && c + 1 < nc) out.write(spaces.data(), static_cast<std::streamsize>(pad));
  };
  for (std::size_t c = 0; c < nc; ++c) put(c, columns_[c].name, false);
  out << "\n";
  std::size_t k = 0;
  for (std::size_t r = 0; r < n_rows_; ++r) {
    for (std::size_t c = 0; c < nc; ++c, ++k) {
      const std::size_t b = k ? ends[k - 1] : 0;
      const Cell& x = at(r, c);
      put(c, std::string_view(shown).substr(b, ends[k] - b), x.kind == Cell::Number || x.kind == Cell::Integer);
    }
    out << "\n";
  }
}

}  // namespace ts::planning
