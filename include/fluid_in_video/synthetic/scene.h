// Synthetic rectified binocular scenes with exact ground truth (ROS-free): a textured static
// room (floor, walls, a box, a lamp) and moving articulated foreground objects made of rigid
// parts, each textured in its own local coordinates, lit by a light that casts shadows (scene
// dependent), seen by two cameras whose exposure may flicker. Deterministic for a given seed.
// Used by the fiv_synth tool (bags) and directly by unit/accuracy tests of every stage.
// The scene's geometry is public (castRay, light): a renderer of other things into the same
// scene (e.g. a fluid surface) uses the very surfaces, shading and shadows rendered here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace synthetic {

// Scene names accepted by SceneParams::scene (see docs/synthetic.md):
//  "walker", "two_objects": the first samples (directional light, no shadows, camera pitched only);
//  "lamp_walker", "hall_objects", "creature_box": rooms lit by a lamp that casts the objects'
//  shadows on the floor and the walls, exposure flickering by +-5 %, cameras pitched and yawed,
//  three layouts and scales.
std::vector<std::string> sceneNames();

struct SceneParams {
  std::string scene = "walker";  // one of sceneNames()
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
  double ambient = -1.0;          // share of light that does not depend on the normal (0..1); < 0: the scene's own
  double exposure_flicker = -1.0; // +- fraction: each camera's exposure in each frame is 1 + u * this, u uniform in
                                  // [-1, 1] (hashed from seed, frame, camera); < 0: the scene's own (0 or 0.05)
  int shadows = -1;               // 1: shadow rays towards the light, 0: none, < 0: the scene's own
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
  cv::Mat right_disparity;            // CV_32FC1, fx*B/z of right_depth (pixels): the left match of right pixel x is x + d
  cv::Mat left_shadow, right_shadow;  // CV_8UC1, 255 where the pixel centre sees static background that the light
                                      // reaches without the objects and not with them (the objects' cast shadow)
  double left_exposure = 1.0;         // exposure factors of this frame (radiance multiplied before noise)
  double right_exposure = 1.0;
  Mesh object_mesh;                   // closed, outward, with per-vertex velocities (m/s), left camera frame; empty on background frames
  Mesh background_mesh;               // closed static background geometry (floor, wall, box), left camera frame
};

// Where a ray first meets the scene (left camera frame, metres).
struct RayHit {
  bool hit = false;
  double distance = 0.0;              // along the unit direction
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, outward
  bool object = false;                // a moving foreground part (else static background)
  std::string part;                   // the solid's name ("floor", "torso", ...)
  Eigen::Vector3d albedo = Eigen::Vector3d::Zero();    // RGB 0..1
  Eigen::Vector3d radiance = Eigen::Vector3d::Zero();  // RGB grey levels as the left camera records it at
                                                       // exposure 1, noise-free: albedo x light, shadows included
};

// The scene's light, left camera frame. Radiance = 255 albedo (ambient ambient_colour +
// (1 - ambient) colour max(0, n.l) visibility falloff); falloff = (reference_distance / r)^2
// for a point light, 1 for a directional one.
struct SceneLight {
  bool point = false;                 // point light (a lamp) or directional
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // point light: where it is
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // directional: unit, towards the light
  double radius = 0.0;                // m, point light: its disc (soft shadow edges)
  double reference_distance = 1.0;    // m, point light: distance of full intensity
  Eigen::Vector3d colour = Eigen::Vector3d::Ones();          // RGB
  Eigen::Vector3d ambient_colour = Eigen::Vector3d::Ones();  // RGB
  double ambient = 0.65;              // 0..1
  bool shadows = false;               // shadow rays are cast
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
  // First surface along the ray origin + s direction (s > 0; left camera frame, direction
  // normalised here) at `time` (seconds), the objects included when with_objects; a miss gives
  // hit = false (every ray from inside the room hits something).
  RayHit castRay(double time, bool with_objects, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;
  SceneLight light() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace synthetic
}  // namespace fiv
