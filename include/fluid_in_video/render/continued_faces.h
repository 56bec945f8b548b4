// The liquid that goes on across the compositor's continued faces (CompositorParams::extend_faces):
// across a side face (x or y of the grid, z up) only the liquid resting on the bottom, per column
// of the face's edge layer the run of liquid cells that starts at the layer's lowest liquid level
// (+ 1 cell); the layer's other liquid cells become air (half a voxel). A pool filling the domain
// up to an open side goes on past it; a sheet or jet crossing the face above the pool ends there
// instead of going on to infinity along the face's normal (straight streaks along the view:
// walker and two_objects through fiv_batch, docs/render.md).
#pragma once

#include "fluid_in_video/common/voxel_grid.h"

#include <array>

namespace fiv {
namespace render {

// g: a level set (negative inside), its background air (> 0). extend: x-, x+, y-, y+, z-, z+.
// fade (m) > 0: the grid grows by that much (whole cells) past every continued side face, over which
// each edge column goes over linearly to a flat pool at the median of the edge columns' pool tops,
// so that past it a flat pool goes on instead of each column's waves (ridges along the face's
// normal: the streaks of docs/render.md); a column with no pool (an object across the face) fills.
// Writes the grid to draw into *out (its origin and dims then differ from g's) and returns true;
// false (out untouched) when no side face is continued or the background is liquid.
bool continuedFaceEdges(const VoxelGrid& g, const std::array<bool, 6>& extend, VoxelGrid* out, float fade = 0.f);

}  // namespace render
}  // namespace fiv
