// Depth of a mesh seen by a pinhole camera, per pixel: where the liquid surface is nearer or
// farther than the real object (the composite must keep the input image where the object is
// in front).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <opencv2/core.hpp>

namespace fiv {
namespace eval_pipeline {

struct Pinhole {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  cv::Size size;                          // image size (pixels)
};

// Nearest z (m, camera frame: z forward) of the mesh's triangles at each pixel centre (pixel
// (u, v) is centred at (u, v)); NaN where no triangle covers the pixel. Triangles with a vertex
// at z <= near (m) are skipped (they cross or lie behind the camera plane).
cv::Mat1f rasterizeDepth(const Mesh& mesh, const Pinhole& camera, double near = 1e-3);

}  // namespace eval_pipeline
}  // namespace fiv
