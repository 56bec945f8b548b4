// Compositor stage (paper §6): the simulated fluid rendered into the left video frame
// (compositor.h), headless through EGL.
//
//   CompositorStage stage(params);               // opens the EGL display
//   CompositorOutput out = stage.process(in);    // in: frame, camera, depths, fluid layers
//
// Every frame comes out: the composite, or the frame itself when there is no fluid (yet), no EGL
// display, or a bad input (then status kDropped with the reason: "published without fluid").
// Scene depth = per-pixel nearest of the background depth (from the background geometry of the
// input: its depth, or its disparity with z = f B / d where d > max(background_min_disparity,
// its min_disparity), made planar where the background is: planar_background) and this frame's
// foreground depth. Layers are rendered in the
// given order (liquid first, smoke over it); a layer given as a closed surface mesh is made a
// level set of surface_voxel_size first.
#pragma once

#include "fluid_in_video/common/background_geometry.h"
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/light_estimate.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace render {

struct CompositorStageParams {
  CompositorParams render;
  std::string egl_platform = "auto";       // auto | device | surfaceless
  double background_min_disparity = 0.0;   // px: background disparities at or below are unknown
  bool planar_background = true;           // the background's planes take their fitted depth (planar_depth.h)
  double planar_background_disparity = 0.3;  // px: a pixel this close to a plane in disparity is on it
  bool light_from_background = true;       // the highlight's light estimated from the background's shading
                                           // (light_estimate.h) on the first frame with a background, when
                                           // it is a lamp; render.light_direction where that fails or the
                                           // best fit is a directional light
  double surface_voxel_size = 0.02;        // m: level set made from a surface-mesh layer
  int surface_band_voxels = 3;             // voxels: its exact-distance band
  std::string validate() const;
};

// Keys: egl_platform, background_min_disparity, planar_background, planar_background_disparity,
// light_from_background, surface_voxel_size, surface_band_voxels and the
// CompositorParams fields (ior ... light_rgb).
void describe(CompositorStageParams* p, ParamList* list);

struct FluidLayer {
  std::string name;                 // for messages ("level_set", "density")
  VoxelGrid grid;                   // level_set or density; empty: `surface` is used
  Mesh surface;                     // closed liquid surface
  Eigen::Isometry3d camera_from_fluid = Eigen::Isometry3d::Identity();  // the grid's / mesh's frame in the camera
  std::string error;                // the input could not be used (conversion, no pose): left out, said why
};

struct CompositorInput {
  double stamp = 0.0;                   // s
  cv::Mat frame;                        // CV_8UC3 RGB, rectified left image
  StereoCamera camera;                  // left intrinsics (baseline unused)
  cv::Mat foreground_depth;             // CV_32FC1 m of this frame, NaN = none; may be empty
  BackgroundGeometryPtr background;     // may be null
  std::vector<FluidLayer> layers;       // may be empty (the frame passes through unchanged)
};

struct CompositorOutput : StageReport {
  cv::Mat composite;                    // CV_8UC3 RGB, always set
};

class CompositorStage {
 public:
  explicit CompositorStage(const CompositorStageParams& params = CompositorStageParams());
  ~CompositorStage();
  const CompositorStageParams& params() const { return params_; }
  // The EGL back end ("" when none: then every frame passes through, reason in egl_error()).
  std::string backend() const;
  const std::string& eglError() const { return egl_error_; }

  CompositorOutput process(const CompositorInput& in);
  // light_from_background: the estimate for the current background (ok false before it is made,
  // or with the reason it failed); a lamp's directionFrom(centroid) is the highlight's light.
  const LightEstimate& backgroundLight() const { return light_estimate_; }
  bool takesBackgroundLight() const { return light_estimate_.ok && light_estimate_.point; }
  std::string updateParams(const CompositorStageParams& params);  // render params only
  void reset() {}  // no state over time but the background depth, which follows the input

 private:
  std::string renderLayer(const CompositorInput& in, const FluidLayer& layer, const cv::Mat& frame,
                          cv::Mat* composite);
  CompositorStageParams params_;
  std::unique_ptr<Compositor> compositor_;
  std::string egl_error_;
  BackgroundGeometryPtr background_;    // the one background_depth_ was made from
  cv::Mat1f background_depth_;
  bool light_tried_ = false;            // the light was estimated (or tried) for this background
  LightEstimate light_estimate_;        // camera frame
};

}  // namespace render
}  // namespace fiv
