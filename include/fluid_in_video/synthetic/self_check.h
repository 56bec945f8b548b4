// Verification of a SceneRenderer's ground truth from its public outputs only (ROS-free):
// used by `fiv_synth --self-check` and by test/core/synthetic. Every figure is an error
// against an independent computation (unprojection + point-to-mesh distance, stereo
// reprojection of colours, advection by the velocity field, finite differences).
#pragma once

#include "fluid_in_video/synthetic/scene.h"

#include <string>
#include <vector>

namespace fiv {
namespace synthetic {

struct SelfCheckParams {
  std::vector<int> frames;          // frame indices to check; empty = every frame
  int pixel_stride = 2;             // check every n-th pixel in x and y (object pixels)
  int background_pixel_stride = 6;  // same for background pixels (distance to the background mesh)
  double tessellation_bound = 3e-3; // m, allowed distance between the analytic surface and its
                                    // 24x48 lat-long mesh (chord error ~1 mm for radius 0.24 m)
  double colour_mean_bound = 2.0;   // grey levels, mean |L - (R - offset)/gain| (noise-free renders)
  double max_angular_speed = 5.0;   // rad/s at speed 1 (every scene part turns slower)
};

struct SelfCheckReport {
  int frames_checked = 0;
  int object_frames_checked = 0;
  // disparity == fx*B/z (pixels), left and right
  double disparity_max_error = 0;
  // left depth unprojected, distance to the mesh it should lie on (m)
  double object_depth_to_mesh_max = 0, object_depth_to_mesh_mean = 0;
  double background_depth_to_mesh_max = 0;
  // per-pixel velocity vs barycentric interpolation of the mesh's vertex velocities (m/s)
  double velocity_vs_mesh_max = 0;
  // stereo: left colour vs the right image sampled at x - d (noise-free, gain/offset and exposures undone)
  double colour_mean_error = 0, colour_p95_error = 0;
  double colour_shifted_mean_error = 0;  // control: the same with a disparity 2 px off
  long colour_samples = 0;
  // advection: visible points moved by velocity*dt, distance to the next frame's mesh (m)
  double advect_to_mesh_max = 0, advect_to_mesh_mean = 0, advect_bound = 0;
  // mesh vertices: |x(t+dt) - x(t) - v dt| at dt and dt/2 (m) and their ratio (2nd order -> ~4)
  double vertex_advect_error = 0, vertex_advect_error_half = 0, vertex_order_ratio = 0;
  // flow vs projection of the advected point (pixels), left and right camera
  double left_flow_max_error = 0, left_flow_mean_error = 0, right_flow_max_error = 0, right_flow_bound = 0;
  double left_flow_bound = 0;
  double background_flow_max = 0;           // finite flow on static background (must be 0)
  double occluded_flow_fraction = 0;        // NaN flow share over object frames (left)
  double object_flow_median = 0;            // median |flow| on object pixels (pixels/frame)
  double mask_fraction_min = 1, mask_fraction_max = 0;  // share of left pixels that are object
  // topology
  int non_watertight_meshes = 0;
  int object_components = 0;                // components of the last object mesh checked
  std::vector<std::string> failures;        // one line per failed bound

  bool passed() const { return failures.empty(); }
  std::string summary() const;              // human-readable figures, one per line
};

SelfCheckReport selfCheck(const SceneRenderer& renderer, const SelfCheckParams& params = SelfCheckParams());

// The same checks on frames the caller supplies (noise-free renders, e.g. deliberately
// corrupted copies); params.frames is ignored, the renderer gives the motion (next meshes).
SelfCheckReport selfCheckFrames(const SceneRenderer& renderer, const std::vector<Frame>& frames,
                                const SelfCheckParams& params = SelfCheckParams());

// Distance from p to the closest triangle of mesh (brute force with bounding-sphere culling);
// when barycentric is given, fills the closest triangle's index and the barycentric coordinates.
double pointToMeshDistance(const Mesh& mesh, const Eigen::Vector3d& p, int* triangle = nullptr,
                           Eigen::Vector3d* barycentric = nullptr);

}  // namespace synthetic
}  // namespace fiv
