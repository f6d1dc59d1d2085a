#include "common/vtk.hpp"

#include "common/checkpoint.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace ts::io {
namespace {

void write_array(std::FILE* f, const VtkArray& a) {
  std::fprintf(f, "        <DataArray type=\"Float64\" Name=\"%s\" NumberOfComponents=\"%d\" "
               "format=\"ascii\">\n", a.name.c_str(), a.components);
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    std::fprintf(f, "%.9g%c", a.values[i], (i + 1) % 12 == 0 ? '\n' : ' ');
  }
  std::fprintf(f, "\n        </DataArray>\n");
}

}  // namespace

void write_vtp(const std::string& path, const VtkPolyData& d) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  const std::size_t n_points = d.points.size() / 3;
  const bool as_lines = !d.lines.empty();
  const std::size_t n_lines = d.lines.size() / 2;
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
               "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n");
  std::fprintf(f, "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"%zu\" "
               "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n_points,
               as_lines ? std::size_t{0} : n_points, as_lines ? n_lines : std::size_t{0});
  std::fprintf(f, "      <Points>\n");
  write_array(f, VtkArray{"Points", 3, d.points});
  std::fprintf(f, "      </Points>\n");
  const char* kind = as_lines ? "Lines" : "Verts";
  const std::size_t n_cells = as_lines ? n_lines : n_points;
  const std::size_t per_cell = as_lines ? 2 : 1;
  std::fprintf(f, "      <%s>\n        <DataArray type=\"Int64\" Name=\"connectivity\" "
               "format=\"ascii\">\n", kind);
  for (std::size_t c = 0; c < n_cells * per_cell; ++c) {
    long long idx = as_lines ? static_cast<long long>(d.lines[c]) : static_cast<long long>(c);
    std::fprintf(f, "%lld%c", idx, (c + 1) % 16 == 0 ? '\n' : ' ');
  }
  std::fprintf(f, "\n        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" "
               "format=\"ascii\">\n");
  for (std::size_t c = 0; c < n_cells; ++c) {
    std::fprintf(f, "%zu%c", (c + 1) * per_cell, (c + 1) % 16 == 0 ? '\n' : ' ');
  }
  std::fprintf(f, "\n        </DataArray>\n      </%s>\n", kind);
  std::fprintf(f, "      <PointData>\n");
  for (const VtkArray& a : d.point_data) write_array(f, a);
  std::fprintf(f, "      </PointData>\n      <CellData>\n");
  for (const VtkArray& a : d.cell_data) write_array(f, a);
  std::fprintf(f, "      </CellData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
  if (std::fclose(f) != 0) throw std::runtime_error(path + ": write failed");
}

void PvdSeries::restore(double max_time) {
  std::FILE* f = std::fopen(path_.c_str(), "r");
  if (!f) return;
  char line[1024];
  while (std::fgets(line, sizeof line, f)) {
    const char* ts = std::strstr(line, "timestep=\"");
    const char* fs = std::strstr(line, "file=\"");
    if (!ts || !fs) continue;
    const double t = std::strtod(ts + 10, nullptr);
    const char* end = std::strchr(fs + 6, '"');
    // The file holds 9 significant digits: allow their rounding.
    if (!end || t > max_time + 1e-8 * std::fabs(max_time)) continue;
    entries_.emplace_back(t, std::string(fs + 6, end));
  }
  std::fclose(f);
}

void PvdSeries::add(double time, const std::string& relative_file) {
  entries_.emplace_back(time, relative_file);
  // Written beside the series and renamed over it: a kill mid-write (found by the DEM SIGKILL
  // test) must leave the previous series, which a resume then restores, not a truncated one.
  const std::string tmp = path_ + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(tmp + ": cannot open for writing");
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
               "  <Collection>\n");
  for (auto& [t, file] : entries_) {
    std::fprintf(f, "    <DataSet timestep=\"%.9g\" part=\"0\" file=\"%s\"/>\n", t, file.c_str());
  }
  std::fprintf(f, "  </Collection>\n</VTKFile>\n");
  if (std::fclose(f) != 0) throw std::runtime_error(tmp + ": cannot write");
  durable_replace(tmp, path_);
}

}  // namespace ts::io
