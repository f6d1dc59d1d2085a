// A picture of a DEM world as SVG, for a person to look at without ParaView: discs filled by
// grain (each grain its own colour), walls as thick grey lines, and optionally the contact
// forces as lines between the centres (to the contact point for walls) whose width is
// proportional to the normal force. Used by `sample` (DIR/sample.svg); the TPSA snapshots
// reuse it, with an underlay (the FE zone's elements coloured by stress, drawn in the same
// frame: the paper's Fig. 4) and marks (broken-bond locations: its Fig. 5).
#pragma once

#include <string>
#include <vector>

#include "dem/vec2.hpp"

namespace ts::dem {

class World;

// A filled polygon drawn under the discs (world coordinates, m).
struct PictureShape {
  std::vector<Vec2> points;
  std::string fill;  // an SVG colour
};

// A marker drawn over the discs (a broken bond), a filled circle.
struct PictureMark {
  Vec2 at;
  std::string colour;
};

struct PictureOptions {
  double width_px = 1000.0;    // picture width; the height follows the aspect of the view
  // View in metres; when x_max <= x_min: the discs' extent, walls clipped to a margin around it.
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
  bool forces = false;         // contact-force lines
  double force_px = 6.0;       // line width of the largest normal force
  std::string title;           // a line of text above the picture (empty: none)
  std::string subtitle;        // a second line (a legend), empty: none
  std::vector<PictureShape> underlay;  // widens the automatic view to include it
  std::vector<PictureMark> marks;
  double mark_px = 3.0;        // marker radius
  bool faint_discs = false;    // discs pale grey (so forces or marks stand out)
};

std::string picture_svg(const World& w, const PictureOptions& o = {});
// Writes picture_svg to `path` (beside and renamed, so a reader never sees half a picture).
void write_picture(const std::string& path, const World& w, const PictureOptions& o = {});

}  // namespace ts::dem
