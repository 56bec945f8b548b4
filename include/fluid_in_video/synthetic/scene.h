// Synthetic rectified binocular scenes with exact ground truth (ROS-free): a textured static
// background (floor, wall, a box) and moving articulated foreground objects made of rigid
// parts, each textured in its own local coordinates. Deterministic for a given seed.
// Used by the fiv_synth tool (bags) and directly by unit/accuracy tests of every stage.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace fiv {
namespace synthetic {

struct SceneParams {
  std::string scene = "walker";  // "walker" (one articulated figure) or "two_objects"
  int width = 320;                // pixels
  int height = 240;               // pixels
  double fx = 300.0;              // pixels (fy = fx), principal point at the image centre
  double baseline = 0.12;         // metres
  int background_frames = 5;      // leading pairs with the empty scene
  int frames = 30;                // pairs with the object(s), after the background ones
  double fps = 15.0;              // frames per second (stamps are index / fps)
  double noise_sigma = 1.5;       // grey levels, Gaussian sensor noise per channel
  double right_gain = 1.04;       // right = gain * left_radiance + offset (uncalibrated cameras)
  double right_offset = -3.0;     // grey levels
  double speed = 1.0;             // multiplies every motion (faster scenes for stress tests)
  unsigned seed = 1;
  int supersample = 2;            // colour samples per pixel side (2 = 2x2, box filter); GT uses pixel centres
  double ambient = 0.65;          // share of light that does not depend on the normal (0..1)
  std::string validate() const;   // empty when usable
};

// Everything known about one pair. Images are CV_8UC3 in RGB order. Per-pixel ground truth
// refers to the left (reference) camera unless named right_.
struct Frame {
  int index = 0;
  double time = 0.0;                  // seconds, index / fps
  bool background_only = false;       // true for the first background_frames pairs
  cv::Mat left_rgb, right_rgb;        // CV_8UC3, noisy, right with gain/offset
  cv::Mat left_mask, right_mask;      // CV_8UC1, 255 = foreground object
  cv::Mat left_depth;                 // CV_32FC1, z in metres of whatever is seen (background too)
  cv::Mat left_disparity;             // CV_32FC1, fx*B/z (pixels), every pixel
  cv::Mat left_velocity;              // CV_32FC3, 3D velocity (m/s) of the seen point, camera frame; 0 on background
  cv::Mat left_flow, right_flow;      // CV_32FC2, exact flow t -> t+1 (pixels); NaN where the point is hidden at t+1
  cv::Mat right_depth;                // CV_32FC1, z in the right camera's frame of what the right camera sees
  cv::Mat right_velocity;             // CV_32FC3, like left_velocity for what the right camera sees (m/s)
  Mesh object_mesh;                   // closed, outward, with per-vertex velocities (m/s), left camera frame; empty on background frames
  Mesh background_mesh;               // closed static background geometry (floor, wall, box), left camera frame
};

class SceneRenderer {
 public:
  explicit SceneRenderer(const SceneParams& params);
  ~SceneRenderer();
  SceneRenderer(SceneRenderer&&) noexcept;
  SceneRenderer& operator=(SceneRenderer&&) noexcept;

  const SceneParams& params() const;
  StereoCamera camera() const;
  int numFrames() const;              // background_frames + frames
  Frame render(int index) const;      // deterministic: same index, same seed -> same Frame
  // Same; with add_noise = false the images are the noise-free radiance (right with gain/offset
  // applied), used by the self-check to compare colours exactly.
  Frame render(int index, bool add_noise) const;
  double frameTime(int index) const;  // seconds, index / fps
  bool hasObject(int index) const;    // index >= background_frames
  // Closed object mesh (union of the parts, one closed component each) with exact per-vertex
  // velocities (m/s), left camera frame, at any time in seconds (motion continues before/after
  // the sequence). Vertices lie exactly on the rendered analytic surfaces.
  Mesh objectMeshAt(double time) const;
  // Transform from stereo_left_optical to a gravity-aligned world (z up) : p_world = R p + t.
  void cameraToWorld(Eigen::Matrix3d* rotation, Eigen::Vector3d* translation) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace synthetic
}  // namespace fiv
