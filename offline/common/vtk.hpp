// ParaView output: VTK XML PolyData (.vtp) files and .pvd time-series collections.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ts::io {

struct VtkArray {
  std::string name;
  int components = 1;           // 1 (scalar) or 3 (vector; 2D data padded with z = 0)
  std::vector<double> values;   // size = count * components
};

// Points plus either vertex cells (one per point) or line cells (pairs of point indices).
struct VtkPolyData {
  std::vector<double> points;            // x, y, z per point
  std::vector<std::int64_t> lines;       // 2 indices per line; empty -> one vertex per point
  std::vector<VtkArray> point_data;
  std::vector<VtkArray> cell_data;
};

void write_vtp(const std::string& path, const VtkPolyData& data);

// A .pvd collection: a list of (time, file) entries, rewritten whole on each add so a
// partially finished run can already be opened in ParaView.
class PvdSeries {
 public:
  PvdSeries() = default;
  explicit PvdSeries(std::string path) : path_(std::move(path)) {}
  void add(double time, const std::string& relative_file);
  // A resumed run: takes back the entries of the existing file up to `max_time`.
  void restore(double max_time);

 private:
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace ts::io
