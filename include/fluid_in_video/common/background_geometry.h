// The static scene's geometry (paper §3.1), made once by the stereo stage from the empty frames
// and shared with the stages that need it: the fluid (static solid) and the compositor (scene
// depth behind the foreground). The offline pipeline hands the stereo stage's pointer on; the
// ROS front ends build one from the latched /fiv/background/* topics.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>

#include <memory>

namespace fiv {

struct BackgroundGeometry {
  double stamp = 0.0;       // s, first background stamp
  cv::Mat1f disparity;      // left reference, px, NaN = unknown (may be empty when only depth is known)
  cv::Mat1f depth;          // m, NaN = unknown; empty = from the disparity
  StereoCamera camera;      // the pair the disparity belongs to
  int min_disparity = 0;    // px, the search range of that disparity
  int max_disparity = 0;
  Mesh mesh;                // 2.5-D surface in the left camera frame (triangulate.h), may be empty
};

using BackgroundGeometryPtr = std::shared_ptr<const BackgroundGeometry>;

}  // namespace fiv
