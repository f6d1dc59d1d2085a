// `tracksettle-offline fem --case CASE.toml --out DIR`: the case file (mesh, material, boundary,
// loads, solver; offline/fem/README.md), the run (geostatic stage when gravity is on, then the
// loading stage) and its outputs (nodes.csv, elements.csv, load_displacement.csv, monitor.csv,
// run.json, vtk/fem.pvd).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/checkpoint.hpp"
#include "fem/model.hpp"

namespace ts::fem {

// [[monitor]]: chosen nodes (ids = indices as in nodes.csv, or the nodes nearest given points)
// and elements written every `every` loading steps to monitor.csv.
struct Monitor {
  std::string name;
  std::vector<std::int64_t> nodes, elements;
  std::int64_t every = 0;  // 0: output_every
};

struct Case {
  double width = 1.0, height = 0.5, grading = 1.0, x_grading = 1.0;
  int nx = 40, ny = 20;
  Material material;
  EdgeBc left = EdgeBc::Roller, right = EdgeBc::Roller, bottom = EdgeBc::Fixed, top = EdgeBc::Free;
  std::vector<Load> loads;
  double time = 0.0;               // loading stage duration (s); or steps
  std::int64_t steps = 0;
  std::array<double, 2> gravity = {0.0, -9.81};
  double static_damping = 0.8;     // local damping of the geostatic stage
  double damping = 0.0;            // local damping of the loading stage (0 = dynamic)
  double static_ratio = 1e-5;      // unbalanced-force ratio ending the geostatic stage
  std::int64_t static_max_steps = 1000000;
  double dt = 0.0;                 // 0 = stable_dt(safety)
  double safety = 0.8;
  std::int64_t output_every = 1000;
  bool vtk = true;
  std::vector<Monitor> monitors;
  std::string file;                // the case file, for messages
};

// Throws io::InputError "FILE: key = value: problem".
Case load_case(const std::string& file);

struct RunOptions {
  bool quiet = false;
  // Checkpoint DIR/checkpoint.bin every checkpoint.every loading steps (0: with every ParaView
  // frame, i.e. every 10 x output_every), at a stop and at the end.
  io::CheckpointOptions checkpoint;
};

struct RunReport {
  double dt = 0.0, wall_s = 0.0;
  std::int64_t static_steps = 0, steps = 0, total_steps = 0, resumed_from = -1;
  double element_steps_per_s = 0.0;
  int plastic_points = 0;
  bool finished = true;            // false: stopped early, resumable with --resume
  bool static_converged = true;    // the geostatic stage reached solver.static_ratio
  double static_ratio = 0.0;
};

RunReport run_case(const Case& c, const std::string& out_dir, const RunOptions& opt);


// Unstructured-grid ParaView file of the deformed mesh with displacement, velocity, stresses
// and plastic strain.
void write_vtu(const std::string& path, const Model& m);

}  // namespace ts::fem
