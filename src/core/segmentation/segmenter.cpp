#include "fluid_in_video/segmentation/segmenter.h"

#include <maxflow.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fiv {
namespace segmentation {

namespace {

// -log(a e^-x + b e^-y) for densities given as -log values.
inline float negLogMix(float wa, float nla, float wb, float nlb) {
  const float ta = std::log(wa) - nla, tb = std::log(wb) - nlb;
  const float m = std::max(ta, tb);
  return -(m + std::log(std::exp(ta - m) + std::exp(tb - m)));
}

inline float sqDist(const cv::Vec3b& a, const cv::Vec3b& b) {
  float s = 0;
  for (int k = 0; k < 3; ++k) {
    const float d = static_cast<float>(a[k]) - b[k];
    s += d * d;
  }
  return s;
}

bool checkImage(const cv::Mat& image, cv::Size expected, std::string* error) {
  if (image.empty() || image.type() != CV_8UC3) {
    if (error) *error = "image must be a non-empty CV_8UC3 (rgb8/bgr8) image";
    return false;
  }
  if (expected.area() > 0 && image.size() != expected) {
    if (error) *error = "image size differs from the background frames";
    return false;
  }
  return true;
}

}  // namespace

void removeSmallBlobs(cv::Mat1b* mask, int min_area) {
  if (min_area <= 0 || mask->empty()) return;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(*mask, labels, stats, centroids, 8, CV_32S);
  std::vector<bool> keep(n, true);
  for (int i = 1; i < n; ++i) keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) >= min_area;
  for (int y = 0; y < mask->rows; ++y)
    for (int x = 0; x < mask->cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && !keep[l]) (*mask)(y, x) = 0;
    }
}

MaskScore scoreMask(const cv::Mat1b& mask, const cv::Mat1b& truth, int tolerance) {
  MaskScore s;
  long inter = 0, uni = 0, diff = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      const bool a = mask(y, x) != 0, b = truth(y, x) != 0;
      inter += a && b;
      uni += a || b;
      diff += a != b;
    }
  s.iou = uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
  s.error_rate = static_cast<double>(diff) / std::max<std::size_t>(1, mask.total());
  // Boundary F-measure: boundary pixels (mask minus its erosion) matched within `tolerance`.
  auto boundary = [](const cv::Mat1b& m) {
    cv::Mat1b bin = m != 0, er;
    cv::erode(bin, er, cv::Mat());
    return cv::Mat1b(bin - er);
  };
  const cv::Mat1b ba = boundary(mask), bb = boundary(truth);
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * tolerance + 1, 2 * tolerance + 1));
  cv::Mat1b da, db;
  cv::dilate(ba, da, k);
  cv::dilate(bb, db, k);
  const double na = cv::countNonZero(ba), nb = cv::countNonZero(bb);
  if (na == 0 && nb == 0) {
    s.boundary_f = 1.0;
  } else if (na > 0 && nb > 0) {
    const double precision = cv::countNonZero(ba & db) / na, recall = cv::countNonZero(bb & da) / nb;
    s.boundary_f = precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
  }
  return s;
}

std::string BackgroundCutParams::validate() const {
  std::ostringstream s;
  const std::string b = background.validate();
  if (!b.empty()) s << b;
  else if (!(mix_alpha >= 0 && mix_alpha <= 1)) s << "mix_alpha must be in [0, 1]";
  else if (fg_components < 1 || fg_components > 32) s << "fg_components must be in [1, 32]";
  else if (fg_min_pixels < 10) s << "fg_min_pixels must be >= 10";
  else if (!(fg_uniform_weight > 0 && fg_uniform_weight <= 1)) s << "fg_uniform_weight must be in (0, 1]";
  else if (!(lambda >= 0)) s << "lambda must be >= 0";
  else if (!(attenuation_k >= 0)) s << "attenuation_k must be >= 0";
  else if (!(attenuation_sigma_z > 0)) s << "attenuation_sigma_z must be > 0";
  else if (min_blob_area < 0) s << "min_blob_area must be >= 0";
  return s.str();
}

BackgroundCut::BackgroundCut(const BackgroundCutParams& params) : params_(params), model_(params.background) {}

bool BackgroundCut::addBackgroundFrame(const cv::Mat& image, std::string* error) {
  if (!checkImage(image, cv::Size(), error)) return false;
  return model_.addFrame(image, error);
}

bool BackgroundCut::finishBackground(std::string* error) {
  const std::string perr = params_.validate();
  if (!perr.empty()) {
    if (error) *error = "invalid parameters: " + perr;
    return false;
  }
  if (!model_.finalize(error)) return false;
  mean8_ = model_.meanImage();
  fg_gmm_ = ColorGmm();
  return true;
}

SegmentationResult BackgroundCut::segment(const cv::Mat& image) {
  SegmentationResult res;
  if (!model_.ready()) {
    res.error = "background model not ready (no background frames yet)";
    return res;
  }
  if (!checkImage(image, mean8_.size(), &res.error)) return res;
  // Without a foreground model yet (first frame, or after a frame without foreground), a first
  // cut with the uniform foreground density seeds the GMM and a second cut uses it.
  const bool had_model = !fg_gmm_.empty();
  res.mask = cut(image);
  updateForegroundModel(image, res.mask);
  if (!had_model && !fg_gmm_.empty()) {
    res.mask = cut(image);
    updateForegroundModel(image, res.mask);
  }
  res.ok = true;
  return res;
}

cv::Mat1b BackgroundCut::cut(const cv::Mat& image) const {
  const int w = image.cols, h = image.rows, n = w * h;
  const float alpha = static_cast<float>(std::clamp(params_.mix_alpha, 1e-6, 1.0 - 1e-6));
  const float uniform_nll = 3.f * std::log(256.f);
  const float wu = static_cast<float>(params_.fg_uniform_weight);

  // Data terms: e_fg = -log p(I | fg), e_bg = -log(alpha p_global + (1 - alpha) p_pixel).
  std::vector<float> e_fg(n), e_bg(n), z(n);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    const cv::Vec3b* brow = mean8_.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      const cv::Vec3b c = row[x];
      e_bg[i] = negLogMix(alpha, model_.globalGmm().negLogLikelihood(c), 1.f - alpha, model_.pixelNegLogLikelihood(x, y, c));
      e_fg[i] = fg_gmm_.empty() || wu >= 1.f ? uniform_nll
                                             : negLogMix(1.f - wu, fg_gmm_.negLogLikelihood(c), wu, uniform_nll);
      z[i] = std::sqrt(sqDist(c, brow[x]));
    }
  }
  // Contrast term, attenuated by background edges (Sun et al., eq. 6).
  double mean_sq = 0;
  long count = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w) { mean_sq += sqDist(image.at<cv::Vec3b>(y, x), image.at<cv::Vec3b>(y, x + 1)); ++count; }
      if (y + 1 < h) { mean_sq += sqDist(image.at<cv::Vec3b>(y, x), image.at<cv::Vec3b>(y + 1, x)); ++count; }
    }
  const double beta = 1.0 / (2.0 * std::max(1.0, mean_sq / std::max(1L, count)));
  const double k2 = params_.attenuation_k * params_.attenuation_k;
  // Sun et al. normalise the background contrast by K, i.e. (||I^B_r - I^B_s|| / K)^2 in units
  // of the mean background contrast; we use K^2 * beta_B * ||.||^2 (beta_B of the background).
  double mean_sq_b = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x + 1 < w; ++x) mean_sq_b += sqDist(mean8_.at<cv::Vec3b>(y, x), mean8_.at<cv::Vec3b>(y, x + 1));
  const double beta_b = 1.0 / (2.0 * std::max(1.0, mean_sq_b / std::max(1, (w - 1) * h)));
  auto weight = [&](int i, int j, cv::Point p, cv::Point q) {
    const double d2 = sqDist(image.at<cv::Vec3b>(p), image.at<cv::Vec3b>(q));
    const double db2 = sqDist(mean8_.at<cv::Vec3b>(p), mean8_.at<cv::Vec3b>(q));
    const double zz = std::max(z[i], z[j]);
    const double att = 1.0 + k2 * beta_b * db2 * std::exp(-zz * zz / params_.attenuation_sigma_z);
    return static_cast<float>(params_.lambda * std::exp(-beta * d2 / att));
  };
  maxflow::Graph<float, float, float> g(n, 2 * n);
  g.add_node(n);
  for (int i = 0; i < n; ++i) {
    // SINK = foreground: cap_source is paid by a foreground pixel.
    const float m = std::min(e_fg[i], e_bg[i]);
    g.add_tweights(i, e_fg[i] - m, e_bg[i] - m);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (x + 1 < w) {
        const float c = weight(i, i + 1, cv::Point(x, y), cv::Point(x + 1, y));
        g.add_edge(i, i + 1, c, c);
      }
      if (y + 1 < h) {
        const float c = weight(i, i + w, cv::Point(x, y), cv::Point(x, y + 1));
        g.add_edge(i, i + w, c, c);
      }
    }
  g.maxflow();
  cv::Mat1b mask(h, w, static_cast<uchar>(0));
  for (int i = 0; i < n; ++i)
    if (g.what_segment(i) == maxflow::Graph<float, float, float>::SINK) mask(i / w, i % w) = 255;
  removeSmallBlobs(&mask, params_.min_blob_area);
  return mask;
}

void BackgroundCut::updateForegroundModel(const cv::Mat& image, const cv::Mat1b& mask) {
  // Foreground GMM (for the next frame), from the confident foreground: the mask eroded once.
  const int w = image.cols, h = image.rows;
  cv::Mat1b confident;
  cv::erode(mask, confident, cv::Mat());
  std::vector<cv::Vec3b> samples;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (confident(y, x)) samples.push_back(image.at<cv::Vec3b>(y, x));
  if (static_cast<int>(samples.size()) >= params_.fg_min_pixels) {
    const std::size_t step = std::max<std::size_t>(1, samples.size() / 4000);
    cv::Mat s(0, 3, CV_64F);
    for (std::size_t k = 0; k < samples.size(); k += step) {
      const cv::Vec3b c = samples[k];
      cv::Mat row = (cv::Mat_<double>(1, 3) << c[0], c[1], c[2]);
      s.push_back(row);
    }
    ColorGmm next;
    if (next.fit(s, params_.fg_components)) fg_gmm_ = std::move(next);
  } else {
    fg_gmm_ = ColorGmm();  // nothing reliable: back to the uniform foreground density
  }
}

// ------------------------------------------------------------------------------------------
std::string Mog2Params::validate() const {
  std::ostringstream s;
  if (history < 1) s << "history must be >= 1";
  else if (!(var_threshold > 0)) s << "var_threshold must be > 0";
  else if (!(learning_rate == -1.0 || (learning_rate >= 0 && learning_rate <= 1))) s << "learning_rate must be -1 or in [0, 1]";
  else if (open_size < 0) s << "open_size must be >= 0";
  else if (min_blob_area < 0) s << "min_blob_area must be >= 0";
  return s.str();
}

struct Mog2Segmenter::Impl {
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog;
};

Mog2Segmenter::Mog2Segmenter(const Mog2Params& params) : params_(params), impl_(new Impl) {
  impl_->mog = cv::createBackgroundSubtractorMOG2(std::max(1, params.history), params.var_threshold, false);
}
Mog2Segmenter::~Mog2Segmenter() = default;

bool Mog2Segmenter::addBackgroundFrame(const cv::Mat& image, std::string* error) {
  if (!checkImage(image, size_, error)) return false;
  size_ = image.size();
  cv::Mat fg;
  impl_->mog->apply(image, fg, -1.0);
  return true;
}

bool Mog2Segmenter::finishBackground(std::string* error) {
  const std::string perr = params_.validate();
  if (!perr.empty()) {
    if (error) *error = "invalid parameters: " + perr;
    return false;
  }
  if (size_.area() == 0) {
    if (error) *error = "no background frames";
    return false;
  }
  ready_ = true;
  return true;
}

SegmentationResult Mog2Segmenter::segment(const cv::Mat& image) {
  SegmentationResult res;
  if (!ready_) {
    res.error = "background model not ready (no background frames yet)";
    return res;
  }
  if (!checkImage(image, size_, &res.error)) return res;
  cv::Mat fg;
  impl_->mog->apply(image, fg, params_.learning_rate);
  res.mask = fg == 255;
  if (params_.open_size > 0) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(params_.open_size, params_.open_size));
    cv::morphologyEx(res.mask, res.mask, cv::MORPH_OPEN, k);
  }
  removeSmallBlobs(&res.mask, params_.min_blob_area);
  res.ok = true;
  return res;
}

std::unique_ptr<Segmenter> makeSegmenter(const std::string& backend, const BackgroundCutParams& bc,
                                         const Mog2Params& mog2) {
  if (backend == "background_cut") return std::make_unique<BackgroundCut>(bc);
  if (backend == "mog2") return std::make_unique<Mog2Segmenter>(mog2);
  return nullptr;
}

}  // namespace segmentation
}  // namespace fiv
