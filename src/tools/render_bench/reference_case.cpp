#include "reference_case.h"

#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/render/compositor_stage.h"
#include "fluid_in_video/render/mesh_level_set.h"
#include "fluid_in_video/render/planar_depth.h"
#include "fluid_in_video/render/scene_depth.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

namespace fiv {
namespace render_tools {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// SSIM map of two grey images (Wang et al. 2004: 11 x 11 Gaussian window, sigma 1.5, 8-bit range).
cv::Mat1f ssimMap(const cv::Mat& a_rgb, const cv::Mat& b_rgb) {
  cv::Mat ga, gb;
  cv::cvtColor(a_rgb, ga, cv::COLOR_RGB2GRAY);
  cv::cvtColor(b_rgb, gb, cv::COLOR_RGB2GRAY);
  cv::Mat1f a, b;
  ga.convertTo(a, CV_32F);
  gb.convertTo(b, CV_32F);
  const cv::Size win(11, 11);
  const auto blur = [&](const cv::Mat1f& x) {
    cv::Mat1f y;
    cv::GaussianBlur(x, y, win, 1.5);
    return y;
  };
  const cv::Mat1f ma = blur(a), mb = blur(b);
  const cv::Mat1f saa = blur(a.mul(a)) - ma.mul(ma), sbb = blur(b.mul(b)) - mb.mul(mb), sab = blur(a.mul(b)) - ma.mul(mb);
  const float c1 = (0.01f * 255) * (0.01f * 255), c2 = (0.03f * 255) * (0.03f * 255);
  cv::Mat1f num = (2 * ma.mul(mb) + c1).mul(2 * sab + c2), den = (ma.mul(ma) + mb.mul(mb) + c1).mul(saa + sbb + c2);
  cv::Mat1f s;
  cv::divide(num, den, s);
  return s;
}

}  // namespace

ReferenceScore scoreAgainstReference(const cv::Mat& composite, const cv::Mat& input,
                                     const synthetic::ReferenceRender& ref) {
  ReferenceScore s;
  const cv::Mat1f ssim = ssimMap(composite, ref.rgb);
  double sum_abs = 0.0, sum_ssim = 0.0;
  for (int y = 0; y < composite.rows; ++y)
    for (int x = 0; x < composite.cols; ++x) {
      const cv::Vec3b c = composite.at<cv::Vec3b>(y, x), r = ref.rgb.at<cv::Vec3b>(y, x), in = input.at<cv::Vec3b>(y, x);
      if (ref.fluid_mask.at<std::uint8_t>(y, x)) {
        ++s.fluid_pixels;
        for (int k = 0; k < 3; ++k) sum_abs += std::abs(int(c[k]) - int(r[k])) / 3.0;
        sum_ssim += ssim(y, x);
      }
      if (ref.occluded_mask.at<std::uint8_t>(y, x)) {
        ++s.occluded_pixels;
        s.occluded_changed += c != in;
      }
    }
  if (s.fluid_pixels > 0) s.mae = sum_abs / s.fluid_pixels, s.ssim = sum_ssim / s.fluid_pixels;
  return s;
}

stereo::GraphCutStereoParams pipelineStereoParams() {
  stereo::GraphCutStereoParams gc;
  gc.max_disparity = 64;  // config/stereo.yaml
  return gc;
}

stereo::StereoResult backgroundStereo(const synthetic::SceneRenderer& ren, int background_frames) {
  const StereoCamera cam = ren.camera();
  cv::Mat3f acc_l(cam.height, cam.width, cv::Vec3f(0, 0, 0)), acc_r = acc_l.clone();
  for (int i = 0; i < background_frames; ++i) {
    const synthetic::Frame b = ren.render(i);
    cv::Mat3f fl, fr;
    b.left_rgb.convertTo(fl, CV_32FC3);
    b.right_rgb.convertTo(fr, CV_32FC3);
    acc_l += fl, acc_r += fr;
  }
  cv::Mat ml, mr;
  acc_l.convertTo(ml, CV_8UC3, 1.0 / background_frames);
  acc_r.convertTo(mr, CV_8UC3, 1.0 / background_frames);
  return stereo::computeDisparity(ml, mr, cv::Mat(), pipelineStereoParams());
}

StageLight stageLight(const synthetic::SceneRenderer& ren, int background_frames, const cv::Mat1f& background_disparity) {
  const StereoCamera cam = ren.camera();
  const stereo::GraphCutStereoParams gc = pipelineStereoParams();
  auto geometry = std::make_shared<BackgroundGeometry>();
  geometry->disparity = background_disparity;
  geometry->camera = cam;
  geometry->min_disparity = gc.min_disparity;
  geometry->max_disparity = gc.max_disparity;
  render::CompositorStageParams params;
  params.light_from_background = true;
  render::CompositorStage stage(params);
  const synthetic::Frame first = ren.render(background_frames);
  render::CompositorInput in;
  in.frame = first.left_rgb;
  in.camera = cam;
  in.background = geometry;
  in.foreground_depth = cv::Mat1f(cam.height, cam.width, std::numeric_limits<float>::quiet_NaN());
  in.foreground_depth.setTo(1.f, first.left_mask);
  StageLight l;
  for (const auto& n : stage.process(in).notes) l.note += n.text;
  l.estimate = stage.backgroundLight();
  l.taken = stage.takesBackgroundLight();
  return l;
}

bool runReferenceCase(const std::string& scene, int frame, render::Compositor* compositor, ReferenceCase* out,
                      std::string* error, SceneDepthSource depth, LightSource light_source) {
  synthetic::SceneParams sp;
  sp.scene = scene;
  sp.frames = frame + 1;
  const std::string perr = sp.validate();
  if (!perr.empty()) return (error ? *error = perr : std::string()), false;
  const synthetic::SceneRenderer ren(sp);
  const StereoCamera cam = ren.camera();
  const int index = sp.background_frames + frame;
  out->scene = scene;
  out->frame = index;
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d t_cw;
  ren.cameraToWorld(&R_cw, &t_cw);

  // The pipeline's scene depth: graph-cut stereo (max_disparity as config/stereo.yaml) on the mean
  // of the background pairs (whole image), then on this pair within the ground-truth mask, its
  // disparities bounded below by the background's minus the pipeline's 1.5 px margin.
  const stereo::GraphCutStereoParams gc = pipelineStereoParams();
  const cv::Mat1f gt_background = ren.render(0).left_depth;
  const stereo::StereoResult bg = backgroundStereo(ren, sp.background_frames);
  if (!bg.ok) return (error ? *error = "background stereo: " + bg.error : std::string()), false;
  cv::Mat1f background_depth = render::disparityToDepth(bg.disparity, cam.fx, cam.baseline, 0.0, gc.min_disparity);
  if (depth == SceneDepthSource::kStereoPlanar) {
    render::PlanarDepthReport pr;
    background_depth = render::planarizeDepth(background_depth, cam.fx * cam.baseline, render::PlanarDepthParams(), &pr);
    out->background_planes = pr.planes;
    out->background_on_planes = pr.pixels_on_planes;
  }
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const float z = background_depth(y, x), g = gt_background(y, x);
      out->stereo_background_bad += std::isfinite(g) && !(std::abs(z - g) <= 0.05f * g);
    }
  const synthetic::Frame f = ren.render(index);
  const cv::Mat1f lower = bg.disparity - 1.5f;
  const stereo::StereoResult fg = stereo::computeDisparity(f.left_rgb, f.right_rgb, f.left_mask, gc, lower);
  if (!fg.ok) return (error ? *error = "stereo: " + fg.error : std::string()), false;
  cv::Mat1f scene_depth;
  if (depth == SceneDepthSource::kExact) scene_depth = f.left_depth;
  else if (!render::combineSceneDepth(depth == SceneDepthSource::kExactBackground ? gt_background : background_depth, stereo::disparityToDepth(fg.disparity, cam, stereo::TriangulationParams()),
                                      &scene_depth, error))
    return false;

  // The liquid (world frame, z up, floor z = 0): a pool 10 cm deep over the floor in view (its
  // sides outside the view, as liquid filling a domain past the view looks; its bottom 2 cm under
  // the floor: no face of the liquid on the floor's) and a ball of water to the object's right as
  // the camera sees it, above the pool.
  Mesh object = f.object_mesh;
  transformMesh(R_cw.cast<float>(), t_cw.cast<float>(), &object);
  Eigen::Vector3f lo, hi;
  boundingBox(object, &lo, &hi);
  const Eigen::Vector3f c = 0.5f * (lo + hi), size = hi - lo;
  const float wide = std::max(size.x(), size.y());
  Eigen::Vector3f pool_lo = Eigen::Vector3f::Constant(1e9f), pool_hi = -pool_lo;
  for (int y = 0; y < cam.height; y += 4)
    for (int x = 0; x < cam.width; x += 4) {
      const Eigen::Vector3d d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
      const synthetic::RayHit h = ren.castRay(f.time, false, Eigen::Vector3d::Zero(), d);
      if (!h.hit || h.part != "floor") continue;
      const Eigen::Vector3f pw = (R_cw * h.point + t_cw).cast<float>();
      pool_lo = pool_lo.cwiseMin(pw), pool_hi = pool_hi.cwiseMax(pw);
    }
  if (!(pool_lo.x() < pool_hi.x())) return (error ? *error = "no floor in view" : std::string()), false;
  const Eigen::Vector3f margin(0.3f, 0.3f, 0.f);
  Mesh liquid_world = makeBox(Eigen::Vector3f(pool_lo.x(), pool_lo.y(), -0.02f) - margin,
                              Eigen::Vector3f(pool_hi.x(), pool_hi.y(), 0.10f) + margin);
  const float r = std::clamp(0.3f * wide, 0.12f, 0.3f);
  Eigen::Vector3f right = R_cw.col(0).cast<float>();
  right.z() = 0.f;
  right.normalize();
  const Eigen::Vector3f ball = Eigen::Vector3f(c.x(), c.y(), 0.f) + right * (0.5f * wide + r + 0.1f) +
                               Eigen::Vector3f(0.f, 0.f, 0.10f + r + 0.15f);
  appendMesh(makeEllipsoid(ball, Eigen::Vector3f::Constant(r), 48, 96), &liquid_world);
  Mesh liquid_cam = liquid_world;
  const Eigen::Matrix3f R_wc = R_cw.transpose().cast<float>();
  const Eigen::Vector3f t_wc = (-(R_cw.transpose() * t_cw)).cast<float>();
  transformMesh(R_wc, t_wc, &liquid_cam);

  // The light as the compositor takes it: the scene's, directional (a lamp: towards it from the ball).
  const synthetic::SceneLight light = ren.light();
  const Eigen::Vector3d ball_cam = (R_wc * ball + t_wc).cast<double>();
  const Eigen::Vector3d towards = light.point ? Eigen::Vector3d(light.position - ball_cam) : light.direction;
  synthetic::ReferenceRenderParams rp;
  rp.light_direction = towards.normalized();
  render::CompositorParams cp;
  if (light_source == LightSource::kScene) cp.light_direction = rp.light_direction.cast<float>();
  if (light_source == LightSource::kBackground) {
    const StageLight l = stageLight(ren, sp.background_frames, bg.disparity);
    out->light_note = l.note;
    if (l.taken) cp.light_direction = l.estimate.directionFrom(l.estimate.centroid).cast<float>();
  }
  out->light_angle_deg = std::acos(std::clamp(double(cp.light_direction.cast<double>().normalized().dot(rp.light_direction)),
                                              -1.0, 1.0)) * 180.0 / M_PI;
  cp.extend_faces.fill(false);  // the liquid is this closed mesh, its faces real
  rp.ior = cp.ior, rp.absorption = cp.absorption.cast<double>(), rp.specular = cp.specular, rp.shininess = cp.shininess;

  auto t0 = std::chrono::steady_clock::now();
  synthetic::ReferenceRender ref;
  if (!synthetic::renderReference(ren, f, liquid_cam, rp, &ref, error)) return false;
  out->ms_reference = msSince(t0);
  out->reference = ref.rgb;
  out->input = f.left_rgb;

  VoxelGrid grid;
  const std::string e = render::meshToLevelSet(liquid_world, 0.02f, 3, &grid);
  if (!e.empty()) return (error ? *error = "liquid level set: " + e : std::string()), false;
  render::FluidVolume vol;
  vol.grid = &grid;
  vol.rotation = R_wc;
  vol.translation = t_wc;
  for (bool bias : {true, false}) {
    cp.discontinuity_bias = bias;
    cv::Mat& composite = bias ? out->composite_bias : out->composite_nobias;
    t0 = std::chrono::steady_clock::now();
    if (!compositor->render(f.left_rgb, scene_depth, cam, vol, cp, &composite, error)) return false;
    if (bias) out->ms_composite = msSince(t0);
    (bias ? out->bias : out->nobias) = scoreAgainstReference(composite, f.left_rgb, ref);
  }
  return true;
}

}  // namespace render_tools
}  // namespace fiv
