#include "fluid_in_video/eval_pipeline/liquid_inside.h"

namespace fiv {
namespace eval_pipeline {

LiquidInside liquidInsideSolid(const VoxelGrid& level_set, const Eigen::Isometry3f& grid_to_solid,
                               const SolidUnion& solid) {
  LiquidInside r;
  for (int z = 0; z < level_set.dims.z(); ++z)
    for (int y = 0; y < level_set.dims.y(); ++y)
      for (int x = 0; x < level_set.dims.x(); ++x) {
        if (!(level_set.at(x, y, z) < 0.f)) continue;
        ++r.liquid_cells;
        if (solid.inside(grid_to_solid * level_set.centre(x, y, z))) ++r.inside_cells;
      }
  return r;
}

LiquidInside& operator+=(LiquidInside& a, const LiquidInside& b) {
  a.liquid_cells += b.liquid_cells;
  a.inside_cells += b.inside_cells;
  return a;
}

}  // namespace eval_pipeline
}  // namespace fiv
