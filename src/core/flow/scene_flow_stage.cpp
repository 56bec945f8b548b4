#include "fluid_in_video/flow/scene_flow_stage.h"

#include "fluid_in_video/flow/extrapolate_flow.h"

#include <cstdio>
#include <stdexcept>

namespace fiv {
namespace flow {

struct SceneFlowStage::Frame {
  double stamp = 0.0;
  cv::Mat left, right, left_mask, right_mask;
  SceneFlowFrame sf;  // depth, masks, right depth
  Mesh mesh;
  StereoCamera camera;
  std::string error;  // empty = usable
  bool emitted = false;
  // Temporal prior: the predicted a -> b flows of the pair after the one measured with this frame
  // as its later frame (empty: none, or the prior is off).
  cv::Mat prior_left, prior_right;
};

std::string SceneFlowStageParams::validate() const {
  std::string e = flow.validate();
  if (!e.empty()) return e;
  e = scene.validate();
  if (!e.empty()) return e;
  if (difference != "backward" && difference != "forward") return "difference must be backward or forward";
  if (!(max_frame_gap > 0)) return "max_frame_gap must be > 0 s";
  return std::string();
}

void describe(SceneFlowStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  FlowParams& f = p->flow;
  l->add("flow_method", &f.method, flowMethods(), "optical flow back end");
  l->add("mask_mode", &f.mask_mode, {"none", "fill", "weight"}, "foreground restriction of the flow");
  l->add("mask_dilate", &f.mask_dilate, "px", R{0, 50}, "masks dilated before use");
  l->add("weight_radius", &f.weight_radius, "px", R{1, 100}, "confidence ramp of mask_mode=weight");
  l->add("fb_sigma", &f.fb_sigma, "px", R{0.01, 10.0}, "forward-backward confidence scale");
  l->add("fb_max_error", &f.fb_max_error, "px", R{0.01, 50.0}, "confidence 0 beyond this forward-backward error");
  l->add("vr_iterations", &f.vr_iterations, "", R{0, 100}, "extra variational refinement iterations (dis_vr)");
  l->add("temporal_prior", &f.temporal_prior,
         "DIS back ends: the previous pair's flow, extrapolated, as the initial flow");
  l->add("fb_fill", &f.fb_fill,
         "forward-backward inconsistent flow on the mask interpolated from the consistent flow (not measured)");
  l->add("fb_fill_scale", &f.fb_fill_scale, "", R{0.1, 1.0}, "fb_fill's interpolation on the image resized by this");
  SceneFlowParams& s = p->scene;
  l->add("use_left", &s.use_left, "use the left camera's flow");
  l->add("use_right", &s.use_right, "use the right camera's flow");
  l->add("depth_tolerance", &s.depth_tolerance, "fraction of z", R{0.001, 1.0}, "vertex-vs-depth visibility test");
  l->add("discontinuity_threshold", &s.discontinuity_threshold, "fraction of z", R{0.001, 1.0},
         "max depth range in the window");
  l->add("discontinuity_radius", &s.discontinuity_radius, "px", R{0, 20}, "half window of the depth tests and fit");
  l->add("depth_fit", &s.depth_fit, "robust plane fit of the depth windows (else single-pixel depths)");
  l->add("max_outlier_fraction", &s.max_outlier_fraction, "", R{0.0, 0.99},
         "window share invalid or off the median before it counts as a discontinuity");
  l->add("min_confidence", &s.min_confidence, "", R{0.0, 1.0}, "flow confidence below this: camera not used");
  l->add("max_camera_disagreement", &s.max_camera_disagreement, "m", R{0.0001, 10.0},
         "left/right displacement predictions further apart: unmeasured");
  l->add("max_speed", &s.max_speed, "m/s", R{0.01, 1000.0}, "faster: unmeasured (outlier)");
  l->add("difference", &p->difference, {"backward", "forward"},
         "backward (t-1 -> t, no latency) or forward (t -> t+1, one frame latency)");
  l->add("max_frame_gap", &p->max_frame_gap, "s", R{1e-6, 1e9}, "a larger stamp gap starts a new sequence");
}

SceneFlowStage::SceneFlowStage(const SceneFlowStageParams& params) : params_(params) {
  params_.flow.forward_backward = true;  // the confidence weights need it
}

std::string SceneFlowStage::updateParams(const SceneFlowStageParams& p) {
  SceneFlowStageParams next = p;
  next.difference = params_.difference;
  next.flow.forward_backward = true;
  const std::string e = next.validate();
  if (!e.empty()) return e;
  params_ = next;
  return std::string();
}

void SceneFlowStage::reset() {
  prev_.reset();
  pending_.reset();
}

void SceneFlowStage::unmeasured(const Frame& f, const std::string& why, SceneFlowOutput* out) {
  out->emitted = true;
  out->stamp = f.stamp;
  out->mesh = f.mesh;
  out->mesh.velocities.assign(out->mesh.positions.size(), Eigen::Vector3f::Zero());
  out->mesh.visible.assign(out->mesh.positions.size(), 0);
  out->measured = false;
  out->debug(formatNote("%.3f: unmeasured (", f.stamp) + why + ")");
}

// Velocities of frame a's mesh from a to b (b later in forward mode, earlier in backward mode);
// the flows out are t -> t+1 of the earlier frame. The a -> b flows start from the prior the
// previous pair left on this pair's earlier frame, and leave the next pair's on the later one.
void SceneFlowStage::measure(const Frame& a, const Frame& b, bool earlier_is_b, SceneFlowOutput* out,
                             Frame* later) const {
  const bool prior = params_.flow.temporal_prior && isDisMethod(params_.flow.method);
  const Frame& start = earlier_is_b ? b : a;  // the frame the previous pair left its prior on
  FlowResult fl, fr;
  try {
    fl = computeFlow(a.left, b.left, a.left_mask, b.left_mask, params_.flow, prior ? start.prior_left : cv::Mat());
    fr = computeFlow(a.right, b.right, a.right_mask, b.right_mask, params_.flow,
                     prior ? start.prior_right : cv::Mat());
    if (prior) {
      later->prior_left = extrapolateFlow(fl.flow, earlier_is_b ? -1 : 1);
      later->prior_right = extrapolateFlow(fr.flow, earlier_is_b ? -1 : 1);
    }
  } catch (const std::exception& e) {
    out->error(formatNote("optical flow failed at %.3f: ", a.stamp) + e.what(), true);
    unmeasured(a, "optical flow failed", out);
    return;
  }
  Mesh mesh = a.mesh;
  try {
    out->stats = computePartialSceneFlow(a.camera, a.sf, b.sf, {fl.flow, fl.confidence}, {fr.flow, fr.confidence},
                                         b.stamp - a.stamp, params_.scene, &mesh);
  } catch (const std::exception& e) {
    out->error(formatNote("scene flow failed at %.3f: ", a.stamp) + e.what(), true);
    unmeasured(a, "scene flow failed", out);
    return;
  }
  const SceneFlowStats& st = out->stats;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%.3f: %d/%d measured (both %d, left %d, right %d), rejected: hidden %d, discontinuity %d, confidence "
                "%d, disagreement %d",
                a.stamp, st.measured, st.vertices, st.measured_both, st.measured_left_only, st.measured_right_only,
                st.rejected_not_visible, st.rejected_discontinuity, st.rejected_confidence, st.rejected_disagreement);
  out->debug(buf);
  out->emitted = true;
  out->stamp = a.stamp;
  out->mesh = std::move(mesh);
  out->measured = true;
  // Flows t -> t+1 at the stamp of t: in backward mode that is b -> a (the backward field of the
  // a -> b computation), stamped b.
  out->flow_stamp = earlier_is_b ? b.stamp : a.stamp;
  out->left_flow = earlier_is_b ? fl.backward : fl.flow;
  out->right_flow = earlier_is_b ? fr.backward : fr.flow;
}

SceneFlowOutput SceneFlowStage::process(const SceneFlowInput& in) {
  SceneFlowOutput out;
  auto f = std::make_shared<Frame>();
  f->stamp = in.stamp;
  f->mesh = in.mesh;
  f->camera = in.camera;
  f->error = in.error;
  if (f->error.empty()) {
    const cv::Size size(in.camera.width, in.camera.height);
    for (const cv::Mat* m : {&in.left, &in.right, &in.left_mask, &in.right_mask, &in.depth})
      if (m->size() != size) f->error = "image sizes differ from camera_info";
    if (f->error.empty() && in.left.type() != in.right.type()) f->error = "left and right images have different types";
    if (f->error.empty() && (in.left_mask.type() != CV_8UC1 || in.right_mask.type() != CV_8UC1))
      f->error = "masks must be CV_8UC1";
    if (f->error.empty() && in.depth.type() != CV_32FC1) f->error = "depth must be CV_32FC1";
  }
  if (f->error.empty()) {
    // Copies: the frame is kept for the next call, the caller's buffers may not live that long.
    f->left = in.left.clone();
    f->right = in.right.clone();
    f->left_mask = in.left_mask.clone();
    f->right_mask = in.right_mask.clone();
    f->sf.depth = in.depth.clone();
    f->sf.left_mask = f->left_mask;
    f->sf.right_mask = f->right_mask;
    prepareSceneFlowFrame(f->camera, &f->sf);
  } else {
    out.error(formatNote("frame %.3f unmeasured: ", in.stamp) + f->error, true);
  }

  if (prev_ && !(f->stamp > prev_->stamp)) {
    out.warn(formatNote("stamp %.3f not after the previous %.3f; sequence restarted", f->stamp, prev_->stamp), true);
    prev_.reset();
  }
  if (prev_ && f->stamp - prev_->stamp > params_.max_frame_gap) prev_.reset();
  const bool pair = prev_ && prev_->error.empty() && f->error.empty() && prev_->camera.width == f->camera.width &&
                    prev_->camera.height == f->camera.height;
  if (params_.difference == "backward") {
    if (pair) measure(*f, *prev_, /*earlier_is_b=*/true, &out, f.get());
    else unmeasured(*f, prev_ ? "predecessor unusable" : "first frame of a sequence", &out);
    f->emitted = true;
  } else {
    if (pending_ && !pending_->emitted) {
      if (pair) measure(*pending_, *f, /*earlier_is_b=*/false, &out, f.get());
      else unmeasured(*pending_, "no usable successor", &out);
      pending_->emitted = true;
    }
    pending_ = f;
  }
  prev_ = f;
  return out;
}

bool SceneFlowStage::pending() const { return pending_ && !pending_->emitted; }

SceneFlowOutput SceneFlowStage::flush(const std::string& why) {
  SceneFlowOutput out;
  if (pending_ && !pending_->emitted) {
    unmeasured(*pending_, why, &out);
    pending_->emitted = true;
  }
  return out;
}

}  // namespace flow
}  // namespace fiv
