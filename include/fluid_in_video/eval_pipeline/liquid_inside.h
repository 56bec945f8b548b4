// How much of the simulated liquid sits inside the real object (none should: the object is a
// solid boundary of the fluid).
#pragma once

#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/eval_pipeline/solid_union.h"

#include <Eigen/Geometry>

#include <cstddef>

namespace fiv {
namespace eval_pipeline {

struct LiquidInside {
  std::size_t liquid_cells = 0;  // cells of the level set < 0
  std::size_t inside_cells = 0;  // of those, centre inside the solid
  double fraction() const { return liquid_cells ? double(inside_cells) / liquid_cells : 0.0; }
};

// level_set: cell-centred, negative inside the liquid, in its own frame; grid_to_solid maps
// that frame into the solid's (e.g. fiv_world -> stereo_left_optical).
LiquidInside liquidInsideSolid(const VoxelGrid& level_set, const Eigen::Isometry3f& grid_to_solid,
                               const SolidUnion& solid);
LiquidInside& operator+=(LiquidInside& a, const LiquidInside& b);

}  // namespace eval_pipeline
}  // namespace fiv
