// One scored frame of the reference-render comparison (fiv_render_reference, test_reference_render):
// a synthetic scene's frame, a liquid placed in it (a pool on the floor round the object's feet and
// a ball of water beside it), the pipeline's scene depth for the compositor (our graph-cut stereo on
// the frame's noisy pair: the background from the mean of the background pairs on the whole image,
// the object on the ground-truth mask), the compositor's output with the depth-discontinuity bias
// on and off, the exact reference picture, and the scores on the liquid's pixels.
#pragma once

#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/light_estimate.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/synthetic/reference_render.h"
#include "fluid_in_video/synthetic/scene.h"

#include <string>

namespace fiv {
namespace render_tools {

struct ReferenceScore {
  int fluid_pixels = 0;           // pixels whose centre sees the liquid first (reference)
  double mae = 0.0;               // grey levels, mean |composite - reference| over them and the channels
  double ssim = 0.0;              // mean SSIM (grey, 11 x 11 Gaussian window, sigma 1.5) over them
  int occluded_pixels = 0;        // pixels where a moving object stands in front of the liquid
  int occluded_changed = 0;       // of them, changed in the composite (any channel)
};

struct ReferenceCase {
  std::string scene;
  int frame = 0;
  cv::Mat input;                  // the compositor's input frame (noisy, as the pipeline sees it)
  cv::Mat reference;              // exact picture (noise-free)
  cv::Mat composite_bias, composite_nobias;
  ReferenceScore bias, nobias;
  int stereo_background_bad = 0;  // pixels with stereo depth off the truth by > 5 % (background, whole image)
  int background_planes = 0, background_on_planes = 0;  // kStereoPlanar: planes used, pixels given their depth
  double light_angle_deg = 0.0;   // the compositor's light against the scene's (at the ball), degrees
  std::string light_note;         // kBackground: what the stage estimated
  double ms_reference = 0.0, ms_composite = 0.0;
};

// Scores a composite against the reference on the reference's liquid pixels (see ReferenceScore).
ReferenceScore scoreAgainstReference(const cv::Mat& composite, const cv::Mat& input,
                                     const synthetic::ReferenceRender& reference);

// Where the compositor's scene depth comes from: the pipeline's stereo (background and object),
// the scene's exact depth map, or the exact background with the object's stereo depth (to tell
// the renderer's error from the depth's, and the background's from the object's).
// kStereoPlanar: the stereo with the background's planes (planar_depth.h) as the compositor stage
// makes it.
enum class SceneDepthSource { kStereo, kStereoPlanar, kExact, kExactBackground };

// The compositor's light (the reference always has the scene's own): the scene's (a lamp: towards
// it from the ball), the configured light_direction (CompositorParams' default), or the one the
// compositor stage takes with light_from_background (compositor_stage.h: a lamp estimated on the
// first frame after the background frames from the background's stereo disparity, the foreground
// left out by the ground-truth mask; else light_direction).
enum class LightSource { kScene, kConfigured, kBackground };

// The pipeline's graph-cut stereo parameters (config/stereo.yaml's search range).
stereo::GraphCutStereoParams pipelineStereoParams();

// The background's disparity as the stereo stage makes it: graph-cut on the mean of the first
// `background_frames` pairs (the whole image).
stereo::StereoResult backgroundStereo(const synthetic::SceneRenderer& ren, int background_frames);

// What a compositor stage with light_from_background does on the first frame after the background
// frames with that disparity as its background (the object left out by the ground-truth mask).
struct StageLight {
  render::LightEstimate estimate;
  bool taken = false;  // the highlight uses it (a lamp)
  std::string note;    // the stage's note
};
StageLight stageLight(const synthetic::SceneRenderer& ren, int background_frames, const cv::Mat1f& background_disparity);

// Builds and scores `frame` of scene `scene` (sceneNames()) with `compositor`. False with *error.
bool runReferenceCase(const std::string& scene, int frame, render::Compositor* compositor, ReferenceCase* out,
                      std::string* error, SceneDepthSource depth = SceneDepthSource::kStereo,
                      LightSource light = LightSource::kScene);

}  // namespace render_tools
}  // namespace fiv
