// Buffered CSV writer. Numbers are written in the shortest form that reads back exactly
// (std::to_chars), so CSV output round-trips bit for bit.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace ts::io {

class CsvWriter {
 public:
  CsvWriter() = default;
  // Opens `path` for writing and writes the header line; throws std::runtime_error on failure.
  CsvWriter(const std::string& path, std::string_view header);
  // Appends to an existing file (a resumed run); writes the header only if the file is empty.
  struct Append {};
  CsvWriter(const std::string& path, std::string_view header, Append);
  // Keeps the header and the rows whose field `column` (0: the first) is <= last (a step or
  // time) of an existing file: what a resumed run rewrites after its checkpoint goes. A torn
  // last line (no newline) goes too.
  static void truncate_after(const std::string& path, double last, int column = 0);
  CsvWriter(CsvWriter&& other) noexcept;
  CsvWriter& operator=(CsvWriter&& other) noexcept;
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();

  CsvWriter& operator<<(double v);
  CsvWriter& operator<<(std::int64_t v);
  CsvWriter& operator<<(int v) { return *this << static_cast<std::int64_t>(v); }
  CsvWriter& operator<<(std::string_view s);
  void end_row();
  void flush();
  bool is_open() const { return file_ != nullptr; }

 private:
  void separator();
  void put(std::string_view s);
  std::FILE* file_ = nullptr;
  std::string path_;
  std::vector<char> buffer_;
  bool row_started_ = false;
};

}  // namespace ts::io
