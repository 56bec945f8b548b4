// Partial scene flow (paper §4.1): for each vertex of the visible mesh of frame a, and each
// camera of the rectified pair that sees it, project it, move it along that camera's optical
// flow a -> b, read the depth of frame b there, lift to 3D; (position_b - position_a) / dt is
// that camera's velocity prediction. Predictions are combined by a weighted mean. ROS-free.
//
// Frame b may be the next frame (forward difference, dt > 0) or the previous one (backward
// difference, dt < 0): the formula is the same.
//
// Per camera:
//  - left: pixel x = project(p); visible when the left depth of a at round(x) is within
//    depth_tolerance (relative) of p.z; flow read bilinearly at x; depth of b read bilinearly
//    at x' = x + flow(x); X_b = unproject(x', z_b(x')).
//  - right: pixel x = projectRight(p); visibility and depth use right-view depth maps obtained
//    by forward-warping the left depth maps of a and b along their disparities (z-buffered:
//    the nearest surface wins), i.e. the right camera's point at b reaches the left reference
//    through the disparity of b; X_b = the right camera's back-projection of x' at that depth,
//    expressed in the left frame (+baseline along x).
//  - depths (depth_fit, default): robust plane fit in the (2r+1)^2 window around x at a and x'
//    at b (see SceneFlowParams::depth_fit); the start point is the camera ray through x at the
//    fitted depth of a, so the displacement is X_b - X_a.
//  - rejected (that camera does not measure the vertex) when: outside the image, not visible,
//    the window around x at a or around x' at b is a depth discontinuity (more than
//    max_outlier_fraction of it invalid or off the median by > discontinuity_threshold * z;
//    without depth_fit: range > discontinuity_threshold * z), any needed depth is invalid
//    (NaN, <= 0), the landing pixel is outside the mask of b (when masks are given), or the
//    flow confidence (forward-backward consistency) at x is below min_confidence.
//  - weight = flow confidence at x (in (0, 1]).
// Combination: weighted mean of the cameras that measured the vertex; when both measured and
// their displacements differ by more than max_camera_disagreement (m) the vertex is
// unmeasured; a speed above max_speed (m/s) also leaves it unmeasured.
// Output: mesh->velocities (m/s, zero where unmeasured) and mesh->visible (1 = measured).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace flow {

struct SceneFlowParams {
  bool use_left = true;                   // use the left camera's flow
  bool use_right = true;                  // use the right camera's flow
  double depth_tolerance = 0.03;          // relative (fraction of z): vertex-vs-depth-map visibility test
  double discontinuity_threshold = 0.05;  // relative (fraction of z): max depth range in the window
  // pixels: half size of the depth window (discontinuity test, fit); a wide window averages the
  // stereo's depth noise, which dominates the velocity along the ray (docs/flow.md)
  int discontinuity_radius = 8;
  // Robust depth: a least-squares plane through the window's inliers (within
  // discontinuity_threshold of the window median), evaluated at the sub-pixel position, gives
  // the depth at a (start point on the camera ray) and at b; the window is a discontinuity when
  // more than max_outlier_fraction of it is invalid or outlying. false: single-pixel depths
  // (bilinear at b, the vertex itself at a) and the range test (max - min <= threshold * z).
  bool depth_fit = true;
  double max_outlier_fraction = 0.1;      // fraction of the window
  double min_confidence = 0.05;           // [0,1]: flow confidence below this rejects a camera
  double max_camera_disagreement = 0.02;  // metres: left/right displacement difference limit
  // m/s: faster predictions are rejected as outliers. Where one object passes in front of another,
  // a vertex of the far one lands on the near one in frame b: its depth jump reads as 2-13 m/s
  // (two_objects, truth <= 1.23 m/s); the fastest object of our scenes moves at 1.84 m/s.
  double max_speed = 4.0;
  std::string validate() const;           // empty when usable, else the reason
};

// Inputs of one frame (a or b). Depth: CV_32FC1 metres, left reference, NaN or <= 0 = unknown.
// Masks: CV_8UC1 (nonzero = foreground) or empty (not used).
struct SceneFlowFrame {
  cv::Mat depth;
  cv::Mat left_mask, right_mask;
  cv::Mat right_depth;  // filled by prepareSceneFlowFrame (forward-warped depth, right view)
};

// One camera's flow from frame a to b, CV_32FC2 (pixels), with its confidence CV_32FC1 in
// [0,1] (empty = 1 everywhere). An empty flow means that camera is not used.
struct CameraFlow {
  cv::Mat flow;
  cv::Mat confidence;
};

struct SceneFlowStats {
  int vertices = 0;
  int measured = 0;             // visible = 1 in the output
  int measured_both = 0;        // measured by both cameras
  int measured_left_only = 0;
  int measured_right_only = 0;
  int rejected_not_visible = 0;    // no camera saw the vertex (outside image or occluded)
  int rejected_discontinuity = 0;  // some camera saw it, but near a depth discontinuity / invalid depth
  int rejected_confidence = 0;     // flow confidence too low / landing outside the mask
  int rejected_disagreement = 0;   // cameras disagree, or speed above max_speed
};

// Right-view depth map (CV_32FC1, NaN where nothing lands) by z-buffered forward warping of a
// left depth map along its disparity.
cv::Mat warpDepthToRight(const StereoCamera& camera, const cv::Mat& left_depth);

// Fills frame->right_depth from frame->depth when it is empty.
void prepareSceneFlowFrame(const StereoCamera& camera, SceneFlowFrame* frame);

// Velocities of mesh (positions at frame a, left camera frame) from a to b, dt = t_b - t_a
// (seconds, non-zero, negative for a backward difference). Frames must have been prepared
// (right_depth filled) when the right camera is used. Throws std::invalid_argument on
// invalid params, dt == 0 or images whose size differs from the camera's.
SceneFlowStats computePartialSceneFlow(const StereoCamera& camera, const SceneFlowFrame& a,
                                       const SceneFlowFrame& b, const CameraFlow& left,
                                       const CameraFlow& right, double dt, const SceneFlowParams& params,
                                       Mesh* mesh);

}  // namespace flow
}  // namespace fiv
