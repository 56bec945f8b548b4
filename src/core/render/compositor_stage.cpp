#include "fluid_in_video/render/compositor_stage.h"

#include "fluid_in_video/render/light_estimate.h"
#include "fluid_in_video/render/mesh_level_set.h"
#include "fluid_in_video/render/planar_depth.h"
#include "fluid_in_video/render/scene_depth.h"

#include <algorithm>
#include <limits>
#include <sstream>

namespace fiv {
namespace render {

std::string CompositorStageParams::validate() const {
  EglPlatform platform;
  if (!parseEglPlatform(egl_platform, &platform)) return "egl_platform must be auto, device or surfaceless";
  if (!(surface_voxel_size > 0)) return "surface_voxel_size must be > 0";
  if (surface_band_voxels < 1) return "surface_band_voxels must be >= 1";
  if (!(planar_background_disparity > 0)) return "planar_background_disparity must be > 0";
  return render.validate();
}

void describe(CompositorStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  const R nonneg = ParamList::atLeast(0.0);
  l->add("egl_platform", &p->egl_platform, {"auto", "device", "surfaceless"},
         "auto: hardware EGL device, then Mesa surfaceless, then a software device");
  l->add("background_min_disparity", &p->background_min_disparity, "px", nonneg,
         "background disparities at or below are unknown");
  l->add("planar_background", &p->planar_background,
         "the background's planes (floor, walls: RANSAC in disparity) take their fitted depth");
  l->add("planar_background_disparity", &p->planar_background_disparity, "px", R{0.01, 10.0},
         "a background pixel this close to a plane in disparity is on it");
  l->add("light_from_background", &p->light_from_background,
         "the highlight's light estimated from the background's shading on the first frame (else light_direction)");
  l->add("surface_voxel_size", &p->surface_voxel_size, "m", R{1e-4, 10.0}, "voxel of the level set made from a surface mesh");
  l->add("surface_band_voxels", &p->surface_band_voxels, "voxels", R{1, 100}, "exact-distance band of that level set");
  CompositorParams& r = p->render;
  l->add("ior", &r.ior, "", R{1.0, 1000.0}, "index of refraction of the liquid");
  l->add("absorption", &r.absorption, "1/m", nonneg, "Beer-Lambert absorption per RGB channel inside the liquid");
  l->add("reflection_scale", &r.reflection_scale, "", R{0.0, 1.0}, "multiplies the Fresnel reflectance (1 = physical)");
  l->add("specular", &r.specular, "", R{0.0, 5.0}, "strength of the light's specular highlight");
  l->add("shininess", &r.shininess, "", R{1.0, 5000.0}, "Phong exponent of the highlight");
  l->add("max_trace_steps", &r.max_trace_steps, "", R{1, 4096}, "sphere-tracing / in-liquid steps per ray");
  l->add("min_step_voxels", &r.min_step_voxels, "voxels", R{0.01, 2.0}, "smallest sphere-tracing step");
  l->add("max_internal_bounces", &r.max_internal_bounces, "", R{0, 16}, "total internal reflections followed");
  l->add("extend_faces", &r.extend_faces,
         "grid faces (x-, x+, y-, y+, z-, z+) across which the liquid's edge cells continue (open sides)");
  l->add("continued_fade", &r.continued_fade, "m", R{0.0, 5.0},
         "past a continued side face, the distance over which its edge goes over to a flat pool (0 = none)");
  l->add("hierarchical_march", &r.hierarchical_march,
         "exact per-pixel march over a min-depth pyramid; false: the fixed steps + bisection");
  l->add("march_step_px", &r.march_step_px, "px", R{0.1, 20.0}, "fixed march: screen-space advance per step");
  l->add("march_step", &r.march_step, "m", R{0.001, 1.0}, "fixed march: longest step");
  l->add("max_march_steps", &r.max_march_steps, "", R{1, 10000}, "march steps per secondary ray");
  l->add("bisection_steps", &r.bisection_steps, "", R{0, 40},
         "refinements of a surface crossing (false position) or of a fixed-march hit (bisection)");
  l->add("discontinuity_bias", &r.discontinuity_bias, "take the far side's colour at depth discontinuities");
  l->add("discontinuity_threshold", &r.discontinuity_threshold, "m", R{0.001, 10.0}, "depth jump treated as a discontinuity");
  l->add("far_side_offset_px", &r.far_side_offset_px, "px", R{0.0, 10.0}, "how far into the far side the colour is fetched");
  l->add("near_plane", &r.near_plane, "m", R{1e-6, 10.0}, "rays closer to the camera plane end");
  l->add("smoke_extinction", &r.smoke_extinction, "", R{0.0, 100.0}, "extinction per unit density (density in 1/m)");
  l->add("smoke_albedo", &r.smoke_albedo, "", R{0.0, 1.0}, "scattering / extinction");
  l->add("smoke_rgb", &r.smoke_rgb, "", R{0.0, 1.0}, "scattering colour");
  l->add("smoke_ambient", &r.smoke_ambient, "", R{0.0, 2.0}, "ambient light fraction");
  l->add("smoke_step_voxels", &r.smoke_step_voxels, "voxels", R{0.05, 4.0}, "ray-marching step");
  l->add("smoke_light_resolution", &r.smoke_light_resolution, "cells", R{1, 512},
         "cells per axis (at most) of the light transmittance volume");
  l->add("light_direction", &r.light_direction, "", ParamList::any(), "towards the light, left camera frame");
  l->add("light_rgb", &r.light_rgb, "", nonneg, "light colour (radiance scale)");
}

CompositorStage::CompositorStage(const CompositorStageParams& params) : params_(params) {
  EglPlatform platform = EglPlatform::kAuto;
  if (!parseEglPlatform(params_.egl_platform, &platform)) {
    egl_error_ = "egl_platform '" + params_.egl_platform + "' (auto, device, surfaceless)";
    return;
  }
  compositor_ = Compositor::create(&egl_error_, platform);
}

CompositorStage::~CompositorStage() = default;

std::string CompositorStage::backend() const { return compositor_ ? compositor_->backend().summary() : std::string(); }

std::string CompositorStage::updateParams(const CompositorStageParams& params) {
  const std::string e = params.render.validate();
  if (!e.empty()) return e;
  params_.render = params.render;
  return std::string();
}

std::string CompositorStage::renderLayer(const CompositorInput& in, const FluidLayer& layer, const cv::Mat& frame,
                                         cv::Mat* composite) {
  VoxelGrid made;
  const VoxelGrid* grid = &layer.grid;
  if (layer.grid.data.empty()) {
    if (layer.surface.empty()) return std::string();  // nothing to render
    const std::string e = meshToLevelSet(layer.surface, float(params_.surface_voxel_size), params_.surface_band_voxels,
                                         &made);
    if (!e.empty()) return "surface mesh: " + e;
    grid = &made;
  }
  if (!(in.camera.fx > 0 && in.camera.fy > 0)) return "no valid camera_info yet";
  if (in.camera.width != frame.cols || in.camera.height != frame.rows) {
    std::ostringstream s;
    s << "camera_info is " << in.camera.width << "x" << in.camera.height << ", the image " << frame.cols << "x"
      << frame.rows;
    return s.str();
  }
  FluidVolume fluid;
  fluid.grid = grid;
  fluid.rotation = layer.camera_from_fluid.rotation().cast<float>();
  fluid.translation = layer.camera_from_fluid.translation().cast<float>();
  cv::Mat1f scene;
  std::string err;
  if (!combineSceneDepth(background_depth_, in.foreground_depth, &scene, &err)) return "scene depth: " + err;
  CompositorParams rp = params_.render;
  if (takesBackgroundLight())
    rp.light_direction = light_estimate_.directionFrom(light_estimate_.centroid).cast<float>();
  if (!compositor_->render(frame, scene, in.camera, fluid, rp, composite, &err)) {
    composite->release();
    return err;
  }
  return std::string();
}

CompositorOutput CompositorStage::process(const CompositorInput& in) {
  CompositorOutput out;
  if (in.background != background_) {
    background_ = in.background;
    background_depth_.release();
    if (background_ && !background_->depth.empty()) {
      background_depth_ = background_->depth;
    }
    // f and T as float32, as stereo_msgs/DisparityImage carries them: both front ends get one depth.
    const double fx = background_ ? static_cast<float>(background_->camera.fx) : 0.0;
    const double baseline = background_ ? static_cast<float>(background_->camera.baseline) : 0.0;
    if (background_ && background_->depth.empty() && !background_->disparity.empty()) {
      background_depth_ = disparityToDepth(background_->disparity, fx, baseline, 0.0,
                                           std::max<double>(background_->min_disparity, params_.background_min_disparity));
    }
    const double fb = fx * baseline;
    if (params_.planar_background && !background_depth_.empty() && fb > 0) {
      PlanarDepthParams pp;
      pp.inlier_disparity = params_.planar_background_disparity;
      background_depth_ = planarizeDepth(background_depth_, fb, pp);
    }
    light_tried_ = false;
    light_estimate_ = LightEstimate();
  }
  // The light from the first frame with a background: its shading where no foreground stands.
  if (params_.light_from_background && !light_tried_ && !background_depth_.empty() &&
      in.frame.size() == background_depth_.size() && in.frame.type() == CV_8UC3) {
    light_tried_ = true;
    cv::Mat1f depth = background_depth_.clone();
    if (in.foreground_depth.size() == depth.size() && in.foreground_depth.type() == CV_32FC1)
      depth.setTo(std::numeric_limits<float>::quiet_NaN(), cv::Mat(in.foreground_depth == in.foreground_depth));
    light_estimate_ = estimateLight(in.frame, depth, in.camera.fx, in.camera.fy, in.camera.cx, in.camera.cy);
    const LightEstimate& e = light_estimate_;
    std::ostringstream s;
    s.precision(3);
    const auto v = [](const Eigen::Vector3d& x) {
      std::ostringstream o;
      o.precision(3);
      o << "(" << x.x() << ", " << x.y() << ", " << x.z() << ")";
      return o.str();
    };
    s << "light from the background: ";
    if (!e.ok) s << e.error << "; light_direction kept";
    else if (!e.point)
      s << "the best fit is a directional light " << v(e.direction) << " (camera frame), not taken (on flat surfaces a "
        << "directional light shades each surface with one grey level, not told from its albedo); light_direction kept";
    else
      s << "a lamp at " << v(e.position) << " m, towards " << v(e.directionFrom(e.centroid))
        << " from the background's centroid " << v(e.centroid) << " m, camera frame; " << e.pixels << " px, rms "
        << e.rms << " grey levels";
    out.info(s.str());  // not taking it is an expected outcome, not a fault
  }
  std::string why;
  cv::Mat composite;
  if (!compositor_) {
    why = "no EGL display";
  } else {
    for (const FluidLayer& layer : in.layers) {
      cv::Mat rendered;
      const std::string e =
          layer.error.empty() ? renderLayer(in, layer, composite.empty() ? in.frame : composite, &rendered) : layer.error;
      if (!e.empty()) why += (why.empty() ? "" : "; ") + layer.name + ": " + e;
      else if (!rendered.empty()) composite = rendered;
    }
  }
  out.composite = composite.empty() ? in.frame : composite;  // no fluid (yet), or an error: the frame itself
  if (!why.empty()) out.drop("published without fluid: " + why);
  return out;
}

}  // namespace render
}  // namespace fiv
