// Velocities of a visual-hull mesh (paper §7): the vertices that a camera sees get
// their velocity from that camera's optic flow and the other frame's hull; velocity
// completion (§4.2) fills in the rest.
//
// For a vertex x (frame t) seen by camera c (its normal faces the camera and it is the nearest
// hull surface along its pixel's ray, by a triangle z-buffer), the flow moves its pixel p to
// p' = p + f_c(p); the ray through p' meets the other frame's hull (occupancy = 0.5, marched
// and interpolated) at X'; v_c = (X' - x) / dt. dt may be negative (the previous frame as the
// other frame: no latency). A vertex seen by several cameras takes the component-wise median of
// their estimates. ROS-free (OpenCV, Eigen; flow from the flow stage's core).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/completion/velocity_completion.h"
#include "fluid_in_video/completion/visual_hull.h"
#include "fluid_in_video/flow/optical_flow.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace completion {

struct HullVelocityParams {
  flow::FlowParams flow;             // per-camera optic flow (flow stage), masked by the silhouettes
  double min_confidence = 0.3;       // forward-backward flow confidence below this: not measured
  double min_facing = 0.2;           // cos: vertex normal . direction to the camera at least this
  double depth_tolerance = 1.0;      // voxels of the hull grid: z-buffer slack of the visibility test
  double max_speed = 4.0;            // m/s: the ray march spans |dt| * max_speed around the vertex depth
  double march_step = 0.25;          // voxels: ray-march step in the other hull
  VelocityCompletionParams velocity; // for the vertices no camera measured
  std::string validate() const;
};

struct HullVelocityResult {
  std::vector<Eigen::Vector3f> velocities;  // one per vertex, m/s
  std::vector<std::uint8_t> measured;       // 1: from flow + hull of some camera
  std::size_t measured_vertices = 0;
  std::vector<std::size_t> seen_per_camera; // vertices visible in each camera
  VelocityCompletionResult completion;      // stats (velocities moved out)
  double ms_flow = 0.0, ms_total = 0.0;
  std::string note;                         // what was skipped, for the log
  std::string error;                        // non-empty: velocities are zero
};

// `mesh`: the hull of frame t (world frame); `other_occupancy`: the occupancy grid of the hull
// of frame t + dt (VisualHullResult::occupancy); images (CV_8UC3 or CV_8UC1) and silhouettes
// (CV_8UC1) of both frames per camera.
HullVelocityResult hullVelocities(const Mesh& mesh, const VoxelGrid& other_occupancy,
                                  const std::vector<CalibratedCamera>& cameras,
                                  const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& other_images,
                                  const std::vector<cv::Mat>& silhouettes, const std::vector<cv::Mat>& other_silhouettes,
                                  double dt, const HullVelocityParams& params);

}  // namespace completion
}  // namespace fiv
