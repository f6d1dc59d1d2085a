#include "common/csv.hpp"

#include "common/checkpoint.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace ts::io {

CsvWriter::CsvWriter(const std::string& path, std::string_view header) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(path + ": cannot open for writing");
  buffer_.reserve(1 << 16);
  put(header);
  put("\n");
}

CsvWriter::CsvWriter(const std::string& path, std::string_view header, Append) : path_(path) {
  file_ = std::fopen(path.c_str(), "a");
  if (!file_) throw std::runtime_error(path + ": cannot open for appending");
  buffer_.reserve(1 << 16);
  std::fseek(file_, 0, SEEK_END);
  if (std::ftell(file_) == 0) {
    put(header);
    put("\n");
  }
}

void CsvWriter::truncate_after(const std::string& path, double last, int column) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return;
  std::string kept, line;
  bool header = true;
  int ch;
  while ((ch = std::fgetc(f)) != EOF) {
    line += static_cast<char>(ch);
    if (ch != '\n') continue;
    std::size_t at = 0;
    for (int k = 0; k < column && at != std::string::npos; ++k) {
      at = line.find(',', at);
      if (at != std::string::npos) ++at;
    }
    if (header || (at != std::string::npos && std::strtod(line.c_str() + at, nullptr) <= last)) kept += line;
    header = false;
    line.clear();
  }
  std::fclose(f);
  // Written beside the file and renamed over it: a kill during a resume leaves the old or the
  // truncated file, never a partial one.
  const std::string tmp = path + ".tmp";
  f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(tmp + ": cannot write");
  const bool ok = std::fwrite(kept.data(), 1, kept.size(), f) == kept.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(tmp + ": cannot write");
  durable_replace(tmp, path);
}

CsvWriter::CsvWriter(CsvWriter&& other) noexcept { *this = std::move(other); }

CsvWriter& CsvWriter::operator=(CsvWriter&& other) noexcept {
  if (this != &other) {
    if (file_) {
      flush();
      std::fclose(file_);
    }
    file_ = std::exchange(other.file_, nullptr);
    path_ = std::move(other.path_);
    buffer_ = std::move(other.buffer_);
    row_started_ = other.row_started_;
  }
  return *this;
}

CsvWriter::~CsvWriter() {
  if (file_) {
    flush();
    std::fclose(file_);
  }
}

void CsvWriter::put(std::string_view s) {
  buffer_.insert(buffer_.end(), s.begin(), s.end());
  if (buffer_.size() > (1u << 16)) flush();
}

void CsvWriter::separator() {
  if (row_started_) buffer_.push_back(',');
  row_started_ = true;
}

CsvWriter& CsvWriter::operator<<(double v) {
  separator();
  char tmp[32];
  if (!std::isfinite(v)) {
    put(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
    return *this;
  }
  auto [end, ec] = std::to_chars(tmp, tmp + sizeof tmp, v);
  (void)ec;
  put(std::string_view(tmp, static_cast<std::size_t>(end - tmp)));
  return *this;
}

CsvWriter& CsvWriter::operator<<(std::int64_t v) {
  separator();
  char tmp[24];
  auto [end, ec] = std::to_chars(tmp, tmp + sizeof tmp, v);
  (void)ec;
  put(std::string_view(tmp, static_cast<std::size_t>(end - tmp)));
  return *this;
}

CsvWriter& CsvWriter::operator<<(std::string_view s) {
  separator();
  put(s);
  return *this;
}

void CsvWriter::end_row() {
  buffer_.push_back('\n');
  row_started_ = false;
  if (buffer_.size() > (1u << 16)) flush();
}

void CsvWriter::flush() {
  if (!file_ || buffer_.empty()) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    buffer_.clear();
    throw std::runtime_error(path_ + ": write failed");
  }
  buffer_.clear();
  std::fflush(file_);
}

}  // namespace ts::io
