// Ballast grains in 2D: a library of angular outlines, their sieve size, disc filling, and a
// particle size distribution given as a sieve table.
//
// Sieve size of a 2D grain: its minimum width (the smallest caliper distance over all
// directions), i.e. the narrowest slot it passes through. Masses are per metre of thickness:
// m = rho * (outline area), so a "percent passing by mass" is a percent of outline area.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dem/clumps.hpp"
#include "dem/vec2.hpp"

namespace ts::track {

using dem::Circle;
using dem::Vec2;

struct Polygon {
  std::vector<Vec2> v;  // counter-clockwise vertices

  double area() const;
  Vec2 centroid() const;
  double min_width() const;    // minimum caliper width of the convex hull
  double max_length() const;   // maximum caliper length (longest vertex-to-vertex distance)
  double circumradius() const;  // largest vertex distance from the centroid
  bool contains(Vec2 p) const;
  double boundary_distance(Vec2 p) const;
  Polygon transformed(double scale, double angle, Vec2 shift) const;  // scale, rotate, move
};

struct GrainTemplate {
  std::string name;
  Polygon outline;  // normalised: centroid at the origin, minimum width 1
};

// The built-in outlines (see offline/track/README.md for what they are and where they come
// from). Each is normalised to unit minimum width.
const std::vector<GrainTemplate>& grain_library();
// Index of a template by name; throws std::invalid_argument naming it when unknown.
std::size_t template_index(const std::string& name);

// A sieve table: aperture sizes (m, ascending) and the mass fraction passing each (0..1,
// non-decreasing, last = 1). Between sieves the distribution is log-linear in size.
struct SieveTable {
  std::vector<double> size;
  std::vector<double> passing;

  // Throws std::invalid_argument with the problem (sizes not ascending, fractions out of range
  // or decreasing, fewer than two sieves, top sieve not 100 %).
  void validate() const;
  double passing_at(double d) const;
  double size_at(double fraction) const;  // inverse (e.g. size_at(0.5) = d50)
};

// Default gradation: the seed paper's ballast (d50 = 38 mm), a curve inside the AS 2758.7
// envelope for railway ballast; see offline/track/README.md for the source and its limits.
SieveTable default_ballast_gradation();

struct FillSettings {
  double r_min = 1.8e-3;  // m, the paper's disc radius range 1.8-16 mm
  double r_max = 16e-3;
  int max_discs = 400;
  // Largest disc as a fraction of the grain's width, so that one disc cannot stand for the
  // whole grain and the corners keep their angularity (gives 10-30 discs per ballast grain).
  double max_radius_fraction = 0.3;
  // Candidate-point spacing as a fraction of r_min; the discs touch to within one spacing.
  double spacing_fraction = 0.5;
};

// A grain filled with discs in its own frame (outline centroid at the origin).
struct FilledGrain {
  std::vector<Circle> discs;
  double outline_area = 0.0;  // m^2
  double disc_area = 0.0;     // m^2, sum of the (non-overlapping) discs
  double touch_tolerance = 0.0;  // m: every disc is within this gap of one placed before it
};

// Fills an outline (already scaled and rotated, centroid at the origin) with non-overlapping
// discs, largest first: each new disc sits where the largest disc fits that also touches (to
// within the candidate spacing) a disc already placed, so the discs form one connected cluster.
// Stops when no disc of r_min fits. Throws std::invalid_argument when not even one disc fits.
FilledGrain fill_grain(const Polygon& outline, const FillSettings& settings);

// A grain to generate: template, sieve size (m), orientation (rad).
struct GrainSpec {
  std::size_t template_index = 0;
  double size = 0.0;
  double angle = 0.0;
  double mass = 0.0;  // kg per metre: density * outline area
};

// Draws grains whose total mass reaches `total_mass` (kg/m) with the sieve table's mass
// distribution: each sieve interval receives its share of the mass, in grains of log-uniform
// size inside the interval, with templates drawn from `templates` and random orientation.
// Deterministic for a given rng state. The list comes out shuffled.
std::vector<GrainSpec> draw_grains(const SieveTable& psd, double total_mass, double density,
                                   const std::vector<std::size_t>& templates, std::mt19937_64& rng);

// Mass-weighted size distribution of a set of grains, evaluated at given sizes (fractions).
double mass_passing(const std::vector<GrainSpec>& grains, double d);
// Mass median size: the size below which half the mass lies (linear in the sorted grains'
// cumulative mass, each grain's mass centred on its size).
double mass_median_size(const std::vector<GrainSpec>& grains);

}  // namespace ts::track
