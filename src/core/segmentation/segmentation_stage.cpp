#include "fluid_in_video/segmentation/segmentation_stage.h"

#include "fluid_in_video/common/fixed_cv_rng.h"
#include "fluid_in_video/segmentation/background_check.h"
#include "fluid_in_video/segmentation/view_correlation.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace fiv {
namespace segmentation {

std::string SegmentationStageParams::validate() const {
  if (backend != "background_cut" && backend != "mog2") return "backend must be background_cut or mog2";
  if (geometry_max_disparity < 1 || geometry_max_disparity > 1024) return "geometry_max_disparity must be in [1, 1024]";
  std::string e = background.validate();
  if (!e.empty()) return e;
  e = bc.validate();
  if (!e.empty()) return e;
  return mog2.validate();
}

void describe(SegmentationStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  describeBackgroundPeriod(&p->background, l);
  l->add("restore_background", &p->restore_background,
         "a stage started past its recorded background period restores the saved model");
  l->add("use_geometry", &p->use_geometry,
         "background_cut: the background's disparity (graph-cut stereo of the mean background pair) as evidence, so "
         "that cast shadows and flicker stay background (false = colour only)");
  l->add("geometry_max_disparity", &p->geometry_max_disparity, "px", R{1, 1024},
         "largest disparity of that background stereo (the stereo stage's max_disparity)");
  describeSegmenters(&p->backend, &p->bc, &p->mog2, l);
}

void describeSegmenters(std::string* backend, BackgroundCutParams* bc, Mog2Params* mog2, ParamList* l) {
  using R = ParamList::Range;
  l->add("backend", backend, {"background_cut", "mog2"}, "foreground extraction back end");
  BackgroundCutParams& b = *bc;
  l->add("bc_gmm_components", &b.background.gmm_components, "", R{1, 32}, "global background colour GMM components");
  l->add("bc_gmm_samples", &b.background.gmm_samples, "px", ParamList::atLeast(100),
         "pixels sampled from the background frames for that GMM");
  l->add("bc_min_sigma", &b.background.min_sigma, "grey levels", R{0.1, 100.0},
         "floor of the per-pixel standard deviation");
  l->add("bc_mix_alpha", &b.mix_alpha, "", R{0.0, 1.0}, "weight of the global GMM in the background likelihood");
  l->add("bc_fg_components", &b.fg_components, "", R{1, 32}, "foreground GMM components");
  l->add("bc_fg_min_pixels", &b.fg_min_pixels, "px", R{10, 1000000},
         "fewer confident foreground pixels: uniform foreground density");
  l->add("bc_fg_uniform_weight", &b.fg_uniform_weight, "", R{0.001, 1.0},
         "weight of the uniform density in the foreground likelihood");
  l->add("bc_lambda", &b.lambda, "-log likelihood", R{0.0, 100.0}, "contrast term weight");
  l->add("bc_attenuation_k", &b.attenuation_k, "", R{0.0, 100.0}, "background-edge attenuation K");
  l->add("bc_attenuation_sigma_z", &b.attenuation_sigma_z, "grey levels", R{0.1, 255.0}, "attenuation sigma_z");
  l->add("bc_min_blob_area", &b.min_blob_area, "px", R{0, 10000000}, "smaller foreground components removed");
  Mog2Params& m = *mog2;
  l->add("mog2_history", &m.history, "frames", R{1, 100000}, "MOG2 model history");
  l->add("mog2_var_threshold", &m.var_threshold, "", R{0.1, 1000.0}, "squared Mahalanobis distance threshold");
  l->add("mog2_learning_rate", &m.learning_rate, "", R{-1.0, 1.0},
         "model update rate after the background frames (0 = frozen, -1 = automatic)");
  l->add("mog2_open_size", &m.open_size, "px", R{0, 51}, "morphological opening (0 = off)");
  l->add("mog2_min_blob_area", &m.min_blob_area, "px", R{0, 10000000}, "smaller foreground components removed");
}

SegmentationStage::SegmentationStage(const SegmentationStageParams& params)
    : params_(params), period_(params.background) {}

void SegmentationStage::reset() {
  period_ = BackgroundPeriod(params_.background);
  bg_left_.clear();
  bg_right_.clear();
  last_background_stamp_ = 0.0;
  seg_.reset();
  bg_grey_.release();
  bg_disparity_.release();
  bg_disparity_max_ = -1;
  geometry_failed_ = false;
  rebuild_ = false;
  saved_ = BackgroundRecord();
}

std::string SegmentationStage::updateParams(const SegmentationStageParams& p) {
  const std::string e = p.validate();
  if (!e.empty()) return e;
  SegmentationStageParams next = p;
  next.backend = params_.backend;  // fixed at start
  next.background = params_.background;
  params_ = next;
  if (seg_) rebuild_ = true;  // the model exists: rebuilt with the new values at the next pair
  return std::string();
}

void SegmentationStage::setBackgroundStore(const std::string& prefix, const BackgroundRecord& saved) {
  store_prefix_ = prefix;
  saved_ = saved;
}

bool SegmentationStage::backgroundGeometry(StageReport* out) {
  if (!bg_disparity_.empty() && bg_disparity_max_ == params_.geometry_max_disparity) return true;
  if (geometry_failed_ && bg_disparity_max_ == params_.geometry_max_disparity) return false;  // logged once
  bg_disparity_.release();
  bg_disparity_max_ = params_.geometry_max_disparity;
  // The mean background pair, as the stereo stage matches it (its background geometry).
  cv::Mat3f acc_l(bg_left_.front().size(), cv::Vec3f(0, 0, 0)), acc_r = acc_l.clone();
  for (std::size_t i = 0; i < bg_left_.size(); ++i) {
    cv::Mat3f fl, fr;
    bg_left_[i].convertTo(fl, CV_32FC3);
    bg_right_[i].convertTo(fr, CV_32FC3);
    acc_l += fl;
    acc_r += fr;
  }
  cv::Mat ml, mr;
  acc_l.convertTo(ml, CV_8UC3, 1.0 / bg_left_.size());
  acc_r.convertTo(mr, CV_8UC3, 1.0 / bg_left_.size());
  stereo::GraphCutStereoParams gp;
  gp.max_disparity = params_.geometry_max_disparity;
  const auto t0 = std::chrono::steady_clock::now();
  const stereo::StereoResult r = stereo::computeDisparity(ml, mr, cv::Mat(), gp);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string why = r.ok ? std::string() : r.error;
  if (r.ok) {
    int known = 0;
    for (int y = 0; y < r.disparity.rows; ++y)
      for (int x = 0; x < r.disparity.cols; ++x) known += std::isfinite(r.disparity(y, x)) && r.disparity(y, x) > 0;
    if (known == 0) why = "no pixel has a disparity";
  }
  if (!why.empty()) {
    geometry_failed_ = true;
    out->warn("background geometry not computed (graph-cut stereo of the mean background pair: " + why +
              "): segmentation from colour only, cast shadows and flicker may be taken as foreground");
    return false;
  }
  geometry_failed_ = false;
  bg_disparity_ = r.disparity;
  out->info(formatNote("background geometry: graph-cut stereo of the mean of %.0f background pairs, 0..%.0f px, %.2f s",
                double(bg_left_.size()), params_.geometry_max_disparity, seconds));
  return true;
}

bool SegmentationStage::buildModels(std::string* err, StageReport* out) {
  const FixedCvRng rng;
  StereoSegmenterParams sp;
  sp.backend = params_.backend;
  sp.background_cut = params_.bc;
  sp.mog2 = params_.mog2;
  sp.use_geometry = params_.use_geometry;
  sp.geometry.max_disparity = std::max(sp.geometry.max_disparity, params_.geometry_max_disparity);
  auto seg = std::make_unique<StereoSegmenter>(sp);
  for (std::size_t i = 0; i < bg_left_.size(); ++i)
    if (!seg->addBackgroundPair(bg_left_[i], bg_right_[i], err)) return false;
  if (!seg->finishBackground(err)) return false;
  if (params_.use_geometry && params_.backend == "background_cut" && !bg_left_.empty() && backgroundGeometry(out) &&
      !seg->setBackgroundDisparity(bg_disparity_, cv::Mat1f(), err))  // the right view's: warped from it
    return false;
  seg_ = std::move(seg);
  bg_grey_ = backgroundGrey(bg_left_);
  return true;
}

bool SegmentationStage::saveBackground(BackgroundRecord* record, std::string* err) const {
  for (std::size_t i = 0; i < bg_left_.size(); ++i)
    if (!cv::imwrite(store_prefix_ + "_bg_left_" + std::to_string(i) + ".png", bg_left_[i]) ||
        !cv::imwrite(store_prefix_ + "_bg_right_" + std::to_string(i) + ".png", bg_right_[i])) {
      *err = "writing " + store_prefix_ + "_bg_*.png failed";
      return false;
    }
  record->valid = true;
  record->start = period_.start();
  record->end = last_background_stamp_;
  record->count = static_cast<int>(bg_left_.size());
  record->path = store_prefix_;
  record->signature = signatureOf({}, bg_left_.front());  // no calibration here: the view only
  return true;
}

void SegmentationStage::finishBackground(double t, SegmentationOutput* out) {
  period_.close();
  std::string err;
  if (period_.received() == 0) {
    out->error(formatNote("the first pair (%.3f) is past the background period (from %.3f, camera_info stamps): no "
                   "empty-scene pair was received and none is learned from foreground; no masks (a respawned node "
                   "restores a saved background, see docs/segmentation.md)",
                   t, period_.start()));
    return;
  }
  if (period_.received() < params_.background.frames)
    out->warn(formatNote("only %.0f of %.0f background pairs received (the others were dropped); the model uses those %.0f",
                  period_.received(), params_.background.frames, period_.received()));
  if (!buildModels(&err, out)) {
    out->error(formatNote("background model failed at %.3f: ", t) + err + "; no masks until the sequence restarts");
    return;
  }
  out->background_built = true;
  out->info(formatNote("background model ready from %.0f pairs (%.3f..%.3f s)", double(bg_left_.size()), period_.start(),
                last_background_stamp_));
  // §3.1 learns the background from an empty scene: an object there from the first pair moves.
  const BackgroundCheck check = checkBackgroundFrames(bg_left_, BackgroundCheckParams());
  if (!check.empty_scene)
    out->error(formatNote("the background pairs %.3f..%.3f are not the empty scene: ", period_.start(), last_background_stamp_) +
               check.line + formatNote(" (the object is there from the first pair?). The background model needs %.0f pairs "
                                "of the empty scene at the start of the bag (background_frames): record them before "
                                "anything enters; the masks of this run are unreliable",
                                params_.background.frames));
  if (store_prefix_.empty()) return;
  if (!saveBackground(&out->record, &err))
    out->warn("background pairs not saved (" + err + "): a respawned node could not restore them");
  else
    out->record_written = true;
}

void SegmentationStage::restoreBackground(double t, SegmentationOutput* out) {
  period_.classify(t);
  period_.close();
  const std::string period = formatNote("(%.3f..%.3f)", saved_.start, saved_.end);
  if (!params_.restore_background) {
    out->error(formatNote("first pair at %.3f is after the background period ", t) + period +
               " of the record and restore_background is false: no model, no masks");
    return;
  }
  bg_left_.clear();
  bg_right_.clear();
  bg_disparity_.release();
  bg_disparity_max_ = -1;
  geometry_failed_ = false;
  std::string err;
  bool ok = true;
  for (int i = 0; ok && i < saved_.count; ++i) {
    const cv::Mat l = cv::imread(saved_.path + "_bg_left_" + std::to_string(i) + ".png", cv::IMREAD_COLOR);
    const cv::Mat r = cv::imread(saved_.path + "_bg_right_" + std::to_string(i) + ".png", cv::IMREAD_COLOR);
    if (l.empty() || r.empty()) {
      err = "cannot read " + saved_.path + "_bg_*_" + std::to_string(i) + ".png";
      ok = false;
    }
    bg_left_.push_back(l);
    bg_right_.push_back(r);
  }
  if (ok) ok = buildModels(&err, out);
  if (!ok) {
    out->error(formatNote("first pair at %.3f is after the background period ", t) + period +
               " but the saved background cannot be restored: " + err +
               "; no masks (a model learned now would be foreground)");
    bg_left_.clear();
    bg_right_.clear();
    return;
  }
  out->background_built = true;
  out->warn(formatNote("started mid-sequence (first pair at %.3f, background %.3f..%.3f): background model restored from "
                "%.0f saved pairs",
                t, saved_.start, saved_.end, saved_.count));
}

SegmentationOutput SegmentationStage::process(const SegmentationInput& in) {
  SegmentationOutput out;
  const double t = in.stamp;
  stamps_.drainInto(&period_);
  period_.observe(t);  // a stamp of the sequence, even when the pair is refused below
  if (in.left.empty() || in.right.empty() || in.left.type() != CV_8UC3 || in.right.type() != CV_8UC3) {
    out.drop("images must be CV_8UC3 (rgb8)");
    return out;
  }
  if (in.left.size() != in.right.size()) {
    out.drop(formatNote("left %.0fx%.0f and right %.0fx%.0f images differ in size", in.left.cols, in.left.rows,
                 in.right.cols, in.right.rows));
    return out;
  }
  if (!period_.started() && saved_.valid && t > saved_.end + 1e-6) {
    const SignatureMatch m = compareSignatures(saved_.signature, signatureOf({}, in.left));
    if (m.same) {
      restoreBackground(t, &out);
    } else {
      out.info(formatNote("the saved background (%.3f..%.3f) is of another input (", saved_.start, saved_.end) + m.why +
               "): this input's background is learned");
      saved_ = BackgroundRecord();
    }
  }
  if (!period_.closed()) {
    if (!bg_left_.empty() && bg_left_.front().size() != in.left.size()) {  // before classify: not counted
      out.drop(formatNote("pair is %.0fx%.0f, the first background pair was %.0fx%.0f", in.left.cols, in.left.rows,
                   bg_left_.front().cols, bg_left_.front().rows));
      return out;
    }
    if (period_.classify(t) == BackgroundPeriod::Decision::kBackground) {
      bg_left_.push_back(in.left.clone());
      bg_right_.push_back(in.right.clone());
      last_background_stamp_ = t;
      if (period_.complete()) finishBackground(t, &out);
      out.status = StageStatus::kBackground;
      out.left_mask = cv::Mat1b(in.left.size(), static_cast<uchar>(0));
      out.right_mask = cv::Mat1b(in.left.size(), static_cast<uchar>(0));
      return out;
    }
    finishBackground(t, &out);  // the first pair after the period: model from the received ones
  }
  if (rebuild_ && seg_) {
    rebuild_ = false;
    std::string err;
    if (!buildModels(&err, &out)) out.error("new parameters not applied, model rebuild failed: " + err);
    else out.info(formatNote("new parameters applied from the pair at %.3f (models rebuilt from %.0f pairs)", t,
                      double(bg_left_.size())));
  }
  if (!seg_) {
    out.drop("no background model (see the error above)");
    return out;
  }
  StereoSegmentation r;
  {
    const FixedCvRng rng;
    r = seg_->segment(in.left, in.right);
  }
  if (!r.ok) {
    out.drop(r.error);
    return out;
  }
  const int foreground = cv::countNonZero(r.left_mask);
  if (foreground == 0) {
    out.debug(formatNote("no foreground in the left image at %.3f", t));
  } else if (foreground > 0.9 * r.left_mask.total()) {
    // Kept (a real close-up can fill the view), but it usually means the background model no
    // longer fits: lighting change, moved camera, wrong background frames.
    out.warn(formatNote("%.0f %% of the left image is foreground at %.3f: lighting change, moved camera or wrong background "
                 "frames?",
                 100.0 * foreground / r.left_mask.total(), t),
             true);
  } else {
    // The geometry can call a changed view background (census survives a global change): warn
    // when what was called background no longer looks like it (0.85 or more on the synthetic
    // scenes' object frames, about -0.9 for an inverted one: test_view_correlation).
    const double c = viewCorrelation(in.left, bg_grey_, r.left_mask);
    if (c < 0.5)
      out.warn(formatNote("the left image's background no longer looks like the background frames at %.3f (correlation "
                   "%.2f): lighting change, moved camera or wrong background frames? the foreground may be missed",
                   t, c),
               true);
  }
  out.left_mask = r.left_mask;
  out.right_mask = r.right_mask;
  return out;
}

}  // namespace segmentation
}  // namespace fiv
