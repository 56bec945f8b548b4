#include "fluid_in_video/completion/visual_hull_stage.h"

#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "fluid_in_video/common/fixed_cv_rng.h"

#include <algorithm>

namespace fiv {
namespace completion {

std::string VisualHullStageParams::validate() const {
  if (cameras.size() < 2) return "cameras: need at least 2";
  if (backend != "background_cut" && backend != "mog2") return "backend must be background_cut or mog2";
  if (!(voxel_size > 0) || !(coarse_voxel_size >= voxel_size)) return "voxel sizes must be > 0, coarse >= fine";
  if (max_misses < 0 || max_misses >= static_cast<int>(cameras.size())) return "max_misses must be in [0, cameras)";
  if (!(max_hold_gap >= 0)) return "max_hold_gap must be >= 0 s";
  std::string e = background.validate();
  if (e.empty()) e = bc.validate();
  if (e.empty()) e = mog2.validate();
  return e;
}

void describe(VisualHullStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  l->add("cameras", &p->cameras, "camera names: /<name>/image_raw and /<name>/camera_info, tf frame of its camera_info");
  describeBackgroundPeriod(&p->background, l);
  segmentation::describeSegmenters(&p->backend, &p->bc, &p->mog2, l);
  l->add("min_area", &p->min_area, "px", R{0, 1e8}, "smaller silhouette components dropped");
  l->add("voxel_size", &p->voxel_size, "m", R{1e-4, 10}, "fine carving pass");
  l->add("coarse_voxel_size", &p->coarse_voxel_size, "m", R{1e-4, 10}, "coarse pass over the box of the camera centres");
  l->add("margin", &p->margin, "m", ParamList::atLeast(0), "around the coarse result");
  l->add("floor_z", &p->floor_z, "m", ParamList::any(), "lowest world z carved (the floor; floor shadows would pierce it)");
  l->add("max_misses", &p->max_misses, "", ParamList::atLeast(0), "cameras allowed to see background at an occupied voxel");
  l->add("estimate_velocities", &p->estimate_velocities,
         "per-camera optic flow to the previous frame and its hull, velocity completion for the rest");
  l->add("max_velocity_gap", &p->max_velocity_gap, "s", ParamList::atLeast(0),
         "a larger gap to the previous frame gives zero velocities");
  l->add("max_hold_gap", &p->max_hold_gap, "s", ParamList::atLeast(0),
         "a bad frame keeps the previous shape while the last hull is at most this old, else an empty mesh");
}

VisualHullStage::VisualHullStage(const VisualHullStageParams& params) : params_(params), period_(params.background) {}

void VisualHullStage::reset() {
  period_ = BackgroundPeriod(params_.background);
  segmenters_.clear();
  failed_ = false;
  have_last_ = false;
  last_mesh_ = Mesh();
  have_prev_ = false;
  prev_images_.clear();
  prev_masks_.clear();
  prev_occupancy_ = VoxelGrid();
}

std::string VisualHullStage::updateParams(const VisualHullStageParams& p) {
  std::string e = p.validate();
  if (!e.empty()) return e;
  // The keys fixed at start: those of the cameras, the background period and the segmenters.
  VisualHullStageParams a = params_, b = p;
  ParamList fixed_a, fixed_b;
  fixed_a.add("cameras", &a.cameras, "");
  fixed_b.add("cameras", &b.cameras, "");
  describeBackgroundPeriod(&a.background, &fixed_a);
  describeBackgroundPeriod(&b.background, &fixed_b);
  segmentation::describeSegmenters(&a.backend, &a.bc, &a.mog2, &fixed_a);
  segmentation::describeSegmenters(&b.backend, &b.bc, &b.mog2, &fixed_b);
  for (const ParamInfo& i : fixed_a.entries())
    if (fixed_a.get(i.name).str() != fixed_b.get(i.name).str()) return i.name + " is fixed once the stage started";
  params_ = p;
  return std::string();
}

void VisualHullStage::finishBackground(double t, VisualHullOutput* out) {
  period_.close();
  if (period_.received() == 0) {
    failed_ = true;
    out->error(formatNote("the first frame (%.3f) is past the background period: no empty-scene frame was received and "
                          "none is learned from foreground; no hulls",
                          t));
    return;
  }
  if (period_.received() < params_.background.frames)
    out->warn(formatNote("only %.0f of %.0f background frames received; the models use those", period_.received(),
                         params_.background.frames));
  for (std::size_t c = 0; c < segmenters_.size(); ++c) {
    std::string err;
    if (!segmenters_[c]->finishBackground(&err)) {
      failed_ = true;
      out->error(params_.cameras[c] + formatNote(": background model failed at %.3f: ", t) + err +
                 "; no hulls until the sequence restarts");
      return;
    }
  }
  out->info(formatNote("background models of %.0f cameras ready from %.0f frames", double(segmenters_.size()),
                       period_.received()));
}

void VisualHullStage::fail(double t, const std::string& why, VisualHullOutput* out) {
  const double age = t - last_stamp_;
  out->held = have_last_ && age > 0 && age <= params_.max_hold_gap;
  out->drop(why + (out->held ? "; previous shape kept" : "; empty mesh (no previous shape within max_hold_gap)"));
  if (!out->held) return;
  out->mesh = last_mesh_;
  out->mesh.visible.assign(out->mesh.numVertices(), 0);
}

VisualHullOutput VisualHullStage::process(const VisualHullInput& in) {
  const FixedCvRng rng;  // the silhouettes' k-means: the same masks on any thread
  VisualHullOutput out;
  const double t = in.stamp;
  const std::size_t n = params_.cameras.size();
  stamps_.drainInto(&period_);
  period_.observe(t);
  if (in.images.size() != n || in.cameras.size() != n || in.errors.size() != n) {
    out.drop(formatNote("%.0f images, %.0f cameras, %.0f error slots for ", double(in.images.size()),
                        double(in.cameras.size()), double(in.errors.size())) +
             std::to_string(n) + " cameras");
    return out;
  }
  std::string bad;  // the first unusable camera
  for (std::size_t c = 0; c < n && bad.empty(); ++c) {
    if (!in.errors[c].empty()) bad = params_.cameras[c] + " " + in.errors[c];
    else if (in.images[c].empty() || in.images[c].type() != CV_8UC3) bad = params_.cameras[c] + " image: not CV_8UC3";
  }
  if (!period_.closed()) {
    if (period_.classify(t) == BackgroundPeriod::Decision::kBackground) {
      out.status = StageStatus::kBackground;
      out.background_period = true;
      if (!bad.empty()) {
        out.drop(bad + "; background frame not used");
        return out;
      }
      if (segmenters_.empty())
        for (std::size_t c = 0; c < n; ++c)
          segmenters_.push_back(segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2));
      for (std::size_t c = 0; c < n; ++c) {
        std::string err;
        if (!segmenters_[c]->addBackgroundFrame(in.images[c], &err)) {
          out.drop(params_.cameras[c] + " background frame: " + err);
          return out;
        }
      }
      if (period_.complete()) finishBackground(t, &out);
      return out;
    }
    finishBackground(t, &out);  // the first frame after the period: models from the received ones
  }
  if (failed_ || segmenters_.empty()) {
    out.drop("no background model (see the error above)");
    return out;
  }
  if (!bad.empty()) {
    fail(t, bad, &out);
    return out;
  }
  std::vector<cv::Mat> masks(n);
  std::string empty_names;
  std::size_t empty_count = 0;
  for (std::size_t c = 0; c < n; ++c) {
    const CalibratedCamera& cam = in.cameras[c];
    if (cam.width != in.images[c].cols || cam.height != in.images[c].rows) {
      fail(t, params_.cameras[c] + " camera_info of another size than its image", &out);
      return out;
    }
    segmentation::SegmentationResult s = segmenters_[c]->segment(in.images[c]);
    if (!s.ok) {
      fail(t, params_.cameras[c] + " silhouette: " + s.error, &out);
      return out;
    }
    segmentation::removeSmallBlobs(&s.mask, params_.min_area);
    masks[c] = s.mask;
    if (cv::countNonZero(masks[c]) == 0) empty_names += (empty_count++ ? ", " : "") + params_.cameras[c];
  }
  out.silhouettes = masks;
  // Empty in every camera: the scene is empty (no object, history forgotten); in some: those
  // cameras' segmentation failed (the hull would be carved to nothing).
  if (empty_count == n) {
    out.note(StageNote::Level::kInfo, "no foreground in any camera: no object, empty mesh", true);
    have_last_ = false;
    have_prev_ = false;
    return out;
  }
  if (empty_count > 0) {
    fail(t, "empty silhouette in " + empty_names + formatNote(" (%.0f of %.0f cameras)", double(empty_count), double(n)),
         &out);
    return out;
  }
  Eigen::Vector3f lo = in.cameras[0].centre().cast<float>(), hi = lo;
  for (const auto& c : in.cameras) {
    lo = lo.cwiseMin(c.centre().cast<float>());
    hi = hi.cwiseMax(c.centre().cast<float>());
  }
  VisualHullParams coarse;
  coarse.min_corner = Eigen::Vector3f(lo.x(), lo.y(), static_cast<float>(params_.floor_z));
  coarse.max_corner = Eigen::Vector3f(hi.x(), hi.y(), hi.z() + 0.2f);
  coarse.voxel_size = static_cast<float>(params_.coarse_voxel_size);
  coarse.smoothing_passes = 0;
  coarse.keep_largest = true;
  coarse.max_misses = params_.max_misses;
  const VisualHullResult c0 = visualHull(in.cameras, masks, coarse);
  if (!c0.error.empty()) {
    fail(t, "coarse hull: " + c0.error, &out);
    return out;
  }
  VisualHullParams fine = coarse;
  boundingBox(c0.mesh, &fine.min_corner, &fine.max_corner);
  fine.min_corner.array() -= static_cast<float>(params_.margin);
  fine.max_corner.array() += static_cast<float>(params_.margin);
  fine.min_corner.z() = std::max(fine.min_corner.z(), static_cast<float>(params_.floor_z));
  fine.voxel_size = static_cast<float>(params_.voxel_size);
  fine.smoothing_passes = 1;
  VisualHullResult r = visualHull(in.cameras, masks, fine);
  if (!r.error.empty()) {
    fail(t, "hull: " + r.error, &out);
    return out;
  }
  r.mesh.velocities.assign(r.mesh.numVertices(), Eigen::Vector3f::Zero());
  r.mesh.visible.assign(r.mesh.numVertices(), 1);
  velocities(t, in.cameras, in.images, masks, &r, &out);
  out.mesh = std::move(r.mesh);
  have_last_ = true;
  last_stamp_ = t;
  last_mesh_ = out.mesh;
  return out;
}

void VisualHullStage::velocities(double t, const std::vector<CalibratedCamera>& cams, const std::vector<cv::Mat>& images,
                                 const std::vector<cv::Mat>& masks, VisualHullResult* hull, VisualHullOutput* out) {
  if (!params_.estimate_velocities) return;
  const double dt = have_prev_ ? prev_stamp_ - t : 0.0;  // < 0: the previous frame, no latency
  if (!have_prev_ || !(dt < 0) || -dt > params_.max_velocity_gap) {
    out->note(StageNote::Level::kInfo, formatNote("no previous frame within %.2f s: zero velocities", params_.max_velocity_gap),
              true);
  } else {
    const HullVelocityResult v = hullVelocities(hull->mesh, prev_occupancy_, cams, images, prev_images_, masks,
                                                prev_masks_, dt, params_.velocity);
    if (!v.error.empty()) {
      out->error("velocities not estimated: " + v.error, true);
    } else {
      hull->mesh.velocities = v.velocities;
      hull->mesh.visible = v.measured;
      if (!v.note.empty()) out->warn(v.note, true);
      out->debug(formatNote("%.0f of %.0f vertices measured, %.0f ms", double(v.measured_vertices),
                            double(hull->mesh.numVertices()), v.ms_total));
    }
  }
  have_prev_ = true;
  prev_stamp_ = t;
  prev_images_.clear();
  for (const cv::Mat& m : images) prev_images_.push_back(m.clone());  // the front end may share its buffers
  prev_masks_ = masks;
  prev_occupancy_ = hull->occupancy;
}

}  // namespace completion
}  // namespace fiv
