#include "synthetic_flow_eval.h"

#include "fluid_in_video/flow/extrapolate_flow.h"
#include "fluid_in_video/flow/flow_io.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fiv {
namespace flow {

namespace {

struct Collected {
  std::vector<double> err, rel;
  long vertices = 0;
};

VelocityScore summarize(Collected& c) {
  VelocityScore s;
  s.vertices = c.vertices;
  s.measured = static_cast<long>(c.err.size());
  s.measured_fraction = c.vertices ? static_cast<double>(s.measured) / c.vertices : 0;
  if (c.err.empty()) return s;
  double sum = 0;
  for (double e : c.err) sum += e;
  s.mean_error = sum / c.err.size();
  s.max_error = *std::max_element(c.err.begin(), c.err.end());
  std::nth_element(c.err.begin(), c.err.begin() + c.err.size() * 99 / 100, c.err.end());
  s.p99_error = c.err[c.err.size() * 99 / 100];
  std::nth_element(c.err.begin(), c.err.begin() + c.err.size() / 2, c.err.end());
  s.median_error = c.err[c.err.size() / 2];
  if (!c.rel.empty()) {
    std::nth_element(c.rel.begin(), c.rel.begin() + c.rel.size() / 2, c.rel.end());
    s.median_relative = c.rel[c.rel.size() / 2];
  }
  return s;
}

// Visible mesh from the ground truth: vertices only (scene flow needs no triangles), plus the
// pixel of each vertex for the ground-truth lookup.
Mesh visibleVertices(const synthetic::Frame& f, const StereoCamera& cam, int stride, std::vector<cv::Point>* pixels) {
  Mesh m;
  pixels->clear();
  for (int y = 0; y < f.left_mask.rows; y += stride)
    for (int x = 0; x < f.left_mask.cols; x += stride) {
      if (!f.left_mask.at<uint8_t>(y, x)) continue;
      const float z = f.left_depth.at<float>(y, x);
      if (!(z > 0) || !std::isfinite(z)) continue;
      m.positions.push_back(cam.unproject(x, y, z).cast<float>());
      pixels->emplace_back(x, y);
    }
  return m;
}

SceneFlowFrame sceneFrame(const synthetic::Frame& f, const StereoCamera& cam) {
  SceneFlowFrame s;
  s.depth = f.left_depth.clone();
  s.left_mask = f.left_mask;
  s.right_mask = f.right_mask;
  prepareSceneFlowFrame(cam, &s);
  return s;
}

void score(const Mesh& m, const std::vector<cv::Point>& px, const synthetic::Frame& f, Collected* c) {
  c->vertices += static_cast<long>(m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    if (!m.visible[i]) continue;
    const cv::Vec3f g = f.left_velocity.at<cv::Vec3f>(px[i]);
    const Eigen::Vector3d gt(g[0], g[1], g[2]);
    const double e = (m.velocities[i].cast<double>() - gt).norm();
    c->err.push_back(e);
    if (gt.norm() > 0.05) c->rel.push_back(e / gt.norm());
  }
}

}  // namespace

// Depth with Gaussian disparity noise (deterministic per frame index).
void addDisparityNoise(const StereoCamera& cam, double sigma, int index, cv::Mat* depth) {
  if (sigma <= 0) return;
  cv::RNG rng(1000 + index);
  for (int y = 0; y < depth->rows; ++y)
    for (int x = 0; x < depth->cols; ++x) {
      float& z = depth->at<float>(y, x);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const double d = cam.disparityFromDepth(z) + rng.gaussian(sigma);
      z = d > 0.5 ? static_cast<float>(cam.depthFromDisparity(d)) : std::numeric_limits<float>::quiet_NaN();
    }
}

SyntheticEvalResult evaluateSyntheticSceneFlow(const SyntheticEvalOptions& o) {
  SyntheticEvalResult r;
  synthetic::SceneRenderer renderer(o.scene);
  const StereoCamera cam = renderer.camera();
  const int first = o.scene.background_frames, last = renderer.numFrames() - 1;
  std::vector<synthetic::Frame> frames(renderer.numFrames());
  std::vector<bool> have(renderer.numFrames(), false);
  auto get = [&](int i) -> const synthetic::Frame& {
    if (!have[i]) {
      frames[i] = renderer.render(i);
      addDisparityNoise(cam, o.disparity_noise, i, &frames[i].left_depth);
      have[i] = true;
    }
    return frames[i];
  };
  Collected fwd, bwd;
  std::map<std::string, double> band_sum, band_wsum, band_w, inner_sum;
  std::map<std::string, long> band_n, inner_n;
  double flow_ms = 0;
  long flow_calls = 0;
  for (int t = first + 1; t + 1 <= last; t += std::max(1, o.frame_step)) {
    const synthetic::Frame &fp = get(t - 1), &fc = get(t), &fn = get(t + 1);
    for (auto& v : fc.object_mesh.velocities) r.peak_speed = std::max(r.peak_speed, static_cast<double>(v.norm()));
    std::vector<cv::Point> px;
    const Mesh mesh = visibleVertices(fc, cam, o.vertex_stride, &px);
    const SceneFlowFrame sp = sceneFrame(fp, cam), sc = sceneFrame(fc, cam), sn = sceneFrame(fn, cam);
    const double dt = renderer.frameTime(t + 1) - renderer.frameTime(t);
    // Forward difference t -> t+1.
    const FlowResult lf = computeFlow(fc.left_rgb, fn.left_rgb, fc.left_mask, fn.left_mask, o.flow);
    const FlowResult rf = computeFlow(fc.right_rgb, fn.right_rgb, fc.right_mask, fn.right_mask, o.flow);
    Mesh m = mesh;
    computePartialSceneFlow(cam, sc, sn, {lf.flow, lf.confidence}, {rf.flow, rf.confidence}, dt, o.scene_flow, &m);
    score(m, px, fc, &fwd);
    // Backward difference t -> t-1.
    const FlowResult lb = computeFlow(fc.left_rgb, fp.left_rgb, fc.left_mask, fp.left_mask, o.flow);
    const FlowResult rb = computeFlow(fc.right_rgb, fp.right_rgb, fc.right_mask, fp.right_mask, o.flow);
    m = mesh;
    const double dtb = renderer.frameTime(t - 1) - renderer.frameTime(t);
    computePartialSceneFlow(cam, sc, sp, {lb.flow, lb.confidence}, {rb.flow, rb.confidence}, dtb, o.scene_flow, &m);
    score(m, px, fc, &bwd);
    flow_ms += lf.milliseconds + rf.milliseconds + lb.milliseconds + rb.milliseconds;
    flow_calls += 4;
    // Boundary accuracy of the left flow t -> t+1 per mask mode.
    cv::Mat inner;
    const int k = 2 * o.boundary_band + 1;
    cv::erode(fc.left_mask, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    const cv::Mat band = fc.left_mask & ~inner;
    for (const std::string& mode : o.mask_modes) {
      FlowParams p = o.flow;
      p.mask_mode = mode;
      const FlowResult f = mode == o.flow.mask_mode ? lf : computeFlow(fc.left_rgb, fn.left_rgb, fc.left_mask, fn.left_mask, p);
      const FlowError be = evaluateFlow(f.flow, fc.left_flow, band);
      const FlowError ie = evaluateFlow(f.flow, fc.left_flow, inner);
      band_sum[mode] += be.epe * be.pixels;
      band_n[mode] += be.pixels;
      inner_sum[mode] += ie.epe * ie.pixels;
      inner_n[mode] += ie.pixels;
      for (int y = 0; y < band.rows; ++y)
        for (int x = 0; x < band.cols; ++x) {
          if (!band.at<uint8_t>(y, x)) continue;
          const cv::Vec2f g = fc.left_flow.at<cv::Vec2f>(y, x), e = f.flow.at<cv::Vec2f>(y, x);
          if (!std::isfinite(g[0]) || !std::isfinite(g[1])) continue;
          const double w = f.confidence.at<float>(y, x);
          band_wsum[mode] += w * std::hypot(e[0] - g[0], e[1] - g[1]);
          band_w[mode] += w;
        }
    }
    ++r.frames;
    frames[t - 1] = synthetic::Frame();  // no longer needed
  }
  r.forward = summarize(fwd);
  r.backward = summarize(bwd);
  for (const std::string& mode : o.mask_modes) {
    r.boundary_epe[mode] = band_n[mode] ? band_sum[mode] / band_n[mode] : 0;
    r.interior_epe[mode] = inner_n[mode] ? inner_sum[mode] / inner_n[mode] : 0;
    r.boundary_epe_weighted[mode] = band_w[mode] > 0 ? band_wsum[mode] / band_w[mode] : 0;
  }
  r.flow_ms = flow_calls ? flow_ms / flow_calls : 0;
  return r;
}

namespace {

double flowPercentile(const cv::Mat& flow, const cv::Mat& mask, double q) {
  std::vector<float> m;
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      if (mask.at<uchar>(y, x) && std::isfinite(f[0]) && std::abs(f[0]) < 1e9f) m.push_back(std::hypot(f[0], f[1]));
    }
  if (m.empty()) return 0;
  std::sort(m.begin(), m.end());
  return m[static_cast<std::size_t>(q * (m.size() - 1))];
}

LargeMotionPair renderPair(const std::string& scene, double speed) {
  synthetic::SceneParams sp;
  sp.scene = scene;
  sp.frames = 12;
  sp.speed = speed;
  const synthetic::SceneRenderer r(sp);
  const int i = sp.background_frames + sp.frames / 2;
  const synthetic::Frame a = r.render(i), b = r.render(i + 1);
  LargeMotionPair p;
  p.speed = speed;
  p.prev = a.left_rgb;
  p.next = b.left_rgb;
  p.mask_prev = a.left_mask;
  p.mask_next = b.left_mask;
  for (int k = i - kLargeMotionHistory; k < i; ++k) {
    const synthetic::Frame h = r.render(k);
    p.history.push_back(h.left_rgb);
    p.history_masks.push_back(h.left_mask);
  }
  p.truth = a.left_flow.clone();
  for (int y = 0; y < p.truth.rows; ++y)
    for (int x = 0; x < p.truth.cols; ++x)
      if (!a.left_mask.at<uchar>(y, x) || !std::isfinite(p.truth.at<cv::Vec2f>(y, x)[0]))
        p.truth.at<cv::Vec2f>(y, x) = cv::Vec2f(1e10f, 1e10f);
  p.p99 = flowPercentile(p.truth, p.mask_prev, 0.99);
  p.max_flow = flowPercentile(p.truth, p.mask_prev, 1.0);
  char name[96];
  std::snprintf(name, sizeof(name), "%s@%.1f", scene.c_str(), speed);
  p.name = name;
  return p;
}

}  // namespace

LargeMotionPair largeMotionPair(const std::string& scene, double p99_flow) {
  // The speed factor also moves the phase of the swinging parts at the rendered frame, so the
  // flow is not linear in it: a few fixed-point steps, the closest one kept.
  LargeMotionPair best = renderPair(scene, 1.0);
  double speed = 1.0;
  for (int it = 0; it < 5 && std::abs(best.p99 - p99_flow) > 0.1 * p99_flow; ++it) {
    speed *= p99_flow / std::max(0.1, best.p99);
    const LargeMotionPair p = renderPair(scene, speed);
    if (std::abs(p.p99 - p99_flow) < std::abs(best.p99 - p99_flow)) best = p;
    else speed = best.speed;  // overshot: step again from the best one with its own ratio
  }
  return best;
}

double largeMotionEpe(const LargeMotionPair& pair, const FlowParams& params) {
  FlowParams q = params;
  q.mask_mode = "fill";
  q.forward_backward = params.fb_fill;  // the fill needs the backward flow
  cv::Mat initial;
  if (q.temporal_prior) {
    std::vector<cv::Mat> frames = pair.history, masks = pair.history_masks;
    frames.push_back(pair.prev);
    masks.push_back(pair.mask_prev);
    for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
      const cv::Mat f = computeFlow(frames[k], frames[k + 1], masks[k], masks[k + 1], q, initial).flow;
      initial = extrapolateFlow(f, 1);
    }
  }
  return evaluateFlow(computeFlow(pair.prev, pair.next, pair.mask_prev, pair.mask_next, q, initial).flow, pair.truth).epe;
}

}  // namespace flow
}  // namespace fiv
