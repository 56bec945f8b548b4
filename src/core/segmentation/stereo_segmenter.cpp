#include "fluid_in_video/segmentation/stereo_segmenter.h"

#include <opencv2/core/utility.hpp>

namespace fiv {
namespace segmentation {

std::string StereoSegmenterParams::validate() const {
  if (backend != "background_cut" && backend != "mog2") return "backend must be background_cut or mog2 (got '" + backend + "')";
  std::string e = backend == "mog2" ? mog2.validate() : background_cut.validate();
  if (e.empty()) e = geometry.validate();
  return e;
}

StereoSegmenter::StereoSegmenter(const StereoSegmenterParams& params)
    : params_(params),
      left_(makeSegmenter(params.backend, params.background_cut, params.mog2)),
      right_(makeSegmenter(params.backend, params.background_cut, params.mog2)) {}

bool StereoSegmenter::ready() const { return left_ && right_ && left_->ready() && right_->ready(); }

bool StereoSegmenter::addBackgroundPair(const cv::Mat& left, const cv::Mat& right, std::string* error) {
  if (!left_ || !right_) {
    if (error) *error = "unknown backend '" + params_.backend + "'";
    return false;
  }
  return left_->addBackgroundFrame(left, error) && right_->addBackgroundFrame(right, error);
}

bool StereoSegmenter::finishBackground(std::string* error) {
  const std::string e = params_.validate();
  if (!e.empty()) {
    if (error) *error = "invalid parameters: " + e;
    return false;
  }
  return left_->finishBackground(error) && right_->finishBackground(error);
}

bool StereoSegmenter::setBackgroundDisparity(const cv::Mat1f& left, const cv::Mat1f& right, std::string* error) {
  if (left.empty() || (!right.empty() && right.size() != left.size())) {
    if (error) *error = "background disparity: empty, or left and right sizes differ";
    return false;
  }
  bg_left_ = left.clone();
  bg_right_ = right.empty() ? warpDisparityToRight(left) : right.clone();
  return true;
}

StereoSegmentation StereoSegmenter::segment(const cv::Mat& left, const cv::Mat& right) {
  StereoSegmentation out;
  if (!left_ || !right_) {
    out.error = "unknown backend '" + params_.backend + "'";
    return out;
  }
  auto* bc_left = dynamic_cast<BackgroundCut*>(left_.get());
  auto* bc_right = dynamic_cast<BackgroundCut*>(right_.get());
  const bool geometry = params_.use_geometry && hasGeometry() && bc_left && bc_right && left.size() == bg_left_.size() &&
                        right.size() == left.size() && left.type() == right.type();
  SegmentationResult l, r;
  if (geometry) {
    // The two views' evidence at once (no random state in it); the cuts stay in order (k-means
    // draws from this thread's RNG, left then right).
    cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& views) {
      for (int v = views.start; v < views.end; ++v)
        (v == 0 ? out.left_evidence : out.right_evidence) =
            v == 0 ? backgroundGeometryEvidence(left, right, bg_left_, true, params_.geometry)
                   : backgroundGeometryEvidence(right, left, bg_right_, false, params_.geometry);
    });
    l = bc_left->segment(left, out.left_evidence);
    r = bc_right->segment(right, out.right_evidence);
  } else {
    l = left_->segment(left);
    r = right_->segment(right);
  }
  if (!l.ok || !r.ok) {
    out.error = !l.ok ? "left: " + l.error : "right: " + r.error;
    return out;
  }
  out.left_mask = l.mask;
  out.right_mask = r.mask;
  out.ok = true;
  return out;
}

}  // namespace segmentation
}  // namespace fiv
