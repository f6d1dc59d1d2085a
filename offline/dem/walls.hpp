// Walls: line segments, each with its own stiffness, friction and endpoint velocities. The two
// end points move independently, so an FE boundary can drive each wall node by node; the force
// a wall takes is also split onto its end points by the linear edge shape functions
// (F1 = (1 - xi) F, F2 = xi F), which preserves resultant, moment and power exactly.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/vec2.hpp"

namespace ts::dem {

// The contact coefficients (kn, ks, friction; damping ratios and rolling friction, < 0 = the
// disc material's) are the wall fields the sub-models of contact_law.hpp declare.
struct Wall : ContactLaw::WallCoefficients {
  std::int64_t id = 0;
  Vec2 p1, p2;     // end points (m)
  Vec2 v1, v2;     // end-point velocities (m/s); equal for a rigid translation
  // Vertex ownership: a vertex shared by two walls produces a contact only through the wall
  // that owns it, so a disc at a corner is never counted twice (the segments of one surface all
  // own their shared vertices: the surface's closest-segment rule counts the disc once).
  // A vertex contact is also dropped when the disc touches the interior of another wall that
  // shares the vertex (flat or concave junctions; Su et al. 2011, Chem. Eng. Sci. 66:6069).
  bool owns_p1 = true, owns_p2 = true;
  std::int32_t vertex1 = -1, vertex2 = -1;  // shared-vertex ids
  // A surface: walls with the same id > 0 are segments of one smooth surface (the FE surface under
  // the ballast, a polyline of near-flat segments). A disc makes one contact with a surface, with
  // its closest segment: its overlap, r - min over the segments of the distance, is continuous as
  // the disc moves and the segments turn. The per-wall rules above are not: a disc on a vertex of
  // two segments turning from flat to concave (a node pushed down under the grain) gains a second
  // face contact with about the first one's overlap in one step, so its force doubles and energy
  // appears from nothing (the ledger bursts of the coupled model, 2.6-7.3e-3 of the input). When
  // the closest segment changes, the contact's history (shear spring, dashpot, rolling) moves with
  // it. A disc in a concave pocket of a surface (a V, or two segments it touches at once) is held by
  // one face at a time, so the rule suits surfaces whose concave curvature radius is well above the
  // discs' radii (an FE surface of 25 mm segments turning by a few degrees under grains); the
  // segments of one surface must share kn, ks, friction, damping and rolling coefficients
  // (World::initialize refuses others). 0: a wall on its own.
  std::int32_t surface = 0;

  // Outputs of the last force evaluation: total force and moment (about the wall midpoint)
  // exerted by the discs on the wall, and its split onto the two end points.
  Vec2 force, force_p1, force_p2;
  double moment = 0.0;
  std::int32_t contacts = 0;
  double power = 0.0;  // W/m: power the wall delivered to its discs at that evaluation, at its velocity then
  // J/m: the work the wall has done on its discs, accumulated over the steps by the trapezoidal rule
  // over each step's move: dt/2 (F^n + F^(n+1)) . v, with the forces before and after the move and v
  // the velocity it moved with (World::finish_integrate, World::finish_forces; EnergyLedger::boundary_work).
  double work = 0.0;

  // Position at the last neighbour-list build (displacement criterion).
  Vec2 p1_build, p2_build;
};

// Marks shared vertices: the first wall (in order) to use a point owns it (and so do the other
// segments of its surface there, Wall::surface).
void assign_vertex_ownership(std::vector<Wall>& walls, double tolerance);

}  // namespace ts::dem
