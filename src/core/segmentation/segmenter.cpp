#include "fluid_in_video/segmentation/segmenter.h"

#include <maxflow.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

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
  else if (!(shadow_weight >= 0 && change_weight >= 0 && shadow_weight + change_weight < 1))
    s << "shadow_weight and change_weight must be >= 0 with a sum below 1";
  else if (!(shadow_weight_appearance_only >= 0 && shadow_weight_appearance_only < 1))
    s << "shadow_weight_appearance_only must be in [0, 1)";
  else if (!(shadow_min_brightness > 0 && shadow_min_brightness < 1 && shadow_max_brightness >= 1 && shadow_max_brightness <= 4))
    s << "shadow brightness range must satisfy 0 < shadow_min_brightness < 1 <= shadow_max_brightness <= 4";
  else if (!(shadow_chroma >= 0 && shadow_chroma <= 1)) s << "shadow_chroma must be in [0, 1]";
  else if (!(geometry_weight >= 0 && geometry_weight <= 50)) s << "geometry_weight must be in [0, 50]";
  else if (!(fg_seed_evidence >= 0 && fg_seed_evidence <= 1)) s << "fg_seed_evidence must be in [0, 1]";
  return s.str();
}

BackgroundCut::BackgroundCut(const BackgroundCutParams& params) : params_(params), model_(params.background) {}

namespace {

cv::Mat1f channelSum(const cv::Mat& image) {
  cv::Mat f;
  image.convertTo(f, CV_32FC3);
  cv::Mat1f sum;
  cv::transform(f, sum, cv::Matx13f(1.f, 1.f, 1.f));
  return sum;
}

}  // namespace

// Exposure of `image` relative to the reference: the median of the per-pixel brightness ratio
// over pixels bright enough to measure it (most pixels are unchanged background).
cv::Mat BackgroundCut::normalizeExposure(const cv::Mat& image, double* gain) const {
  *gain = 1.0;
  if (!params_.compensate_exposure || exposure_reference_.empty() || exposure_reference_.size() != image.size()) return image;
  const cv::Mat1f sum = channelSum(image);
  std::vector<float> ratios;
  ratios.reserve(image.total() / 4);
  for (int y = 0; y < sum.rows; y += 2)
    for (int x = 0; x < sum.cols; x += 2) {
      const float ref = exposure_reference_(y, x);
      if (ref > 60.f && ref < 700.f) ratios.push_back(sum(y, x) / ref);
    }
  if (ratios.size() < 100) return image;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double g = ratios[ratios.size() / 2];
  if (!(g > 0.5 && g < 2.0)) return image;  // not an exposure change: leave it to the model
  *gain = g;
  cv::Mat out;
  image.convertTo(out, CV_8UC3, 1.0 / g);
  return out;
}

bool BackgroundCut::addBackgroundFrame(const cv::Mat& image, std::string* error) {
  if (!checkImage(image, cv::Size(), error)) return false;
  if (params_.compensate_exposure && exposure_reference_.empty()) {
    exposure_reference_ = channelSum(image);
    return model_.addFrame(image, error);
  }
  double g = 1.0;
  return model_.addFrame(normalizeExposure(image, &g), error);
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

SegmentationResult BackgroundCut::segment(const cv::Mat& image) { return segment(image, cv::Mat1f()); }

SegmentationResult BackgroundCut::segment(const cv::Mat& image_in, const cv::Mat1f& evidence) {
  SegmentationResult res;
  if (!model_.ready()) {
    res.error = "background model not ready (no background frames yet)";
    return res;
  }
  if (!checkImage(image_in, mean8_.size(), &res.error)) return res;
  if (!evidence.empty() && evidence.size() != image_in.size()) {
    res.error = "geometric evidence size differs from the image";
    return res;
  }
  const cv::Mat image = normalizeExposure(image_in, &last_exposure_);
  // Without a foreground model yet (first frame, or after a frame without foreground), a first
  // cut with the uniform foreground density seeds the GMM and a second cut uses it.
  const bool had_model = !fg_gmm_.empty();
  res.mask = cut(image, evidence);
  updateForegroundModel(image, res.mask, evidence, !had_model);
  if (!had_model && !fg_gmm_.empty()) {
    res.mask = cut(image, evidence);
    updateForegroundModel(image, res.mask, evidence, false);
  }
  res.ok = true;
  return res;
}

namespace {

// -log of the shadow model's density at colour c (Horprasert et al.'s brightness and
// chromaticity distortion in units of the pixel's sigmas; density per unit colour volume).
float shadowNegLogLikelihood(const cv::Vec3b& c, const cv::Vec3f& mean, const cv::Vec3f& sigma, const BackgroundCutParams& p) {
  float ue = 0, ee = 0, uu = 0, log_sigma = 0;
  for (int k = 0; k < 3; ++k) {
    const float u = c[k] / sigma[k], e = mean[k] / sigma[k];
    ue += u * e;
    ee += e * e;
    uu += u * u;
    log_sigma += std::log(sigma[k]);
  }
  const float norm_e = std::max(1.f, std::sqrt(ee));
  const float a = ue / std::max(ee, 1e-6f);                  // brightness distortion
  const float cd2 = std::max(0.f, uu - a * a * ee);          // chromaticity distortion^2
  const float lo = static_cast<float>(p.shadow_min_brightness), hi = static_cast<float>(p.shadow_max_brightness);
  const float ac = std::clamp(a, lo, hi);
  const float along = (a - ac) * norm_e;                    // beyond the brightness range: Gaussian tail
  const float tau2 = 1.f + std::pow(static_cast<float>(p.shadow_chroma) * ac * norm_e, 2.f);
  return std::log((hi - lo) * norm_e) + 0.5f * along * along + std::log(2.f * static_cast<float>(M_PI) * tau2) +
         0.5f * cd2 / tau2 + log_sigma;
}

// -log(sum_i w_i exp(-e_i)) over the terms with w_i > 0.
inline float negLogMix3(float w0, float e0, float w1, float e1, float w2, float e2) {
  float t[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                -std::numeric_limits<float>::infinity()};
  if (w0 > 0) t[0] = std::log(w0) - e0;
  if (w1 > 0) t[1] = std::log(w1) - e1;
  if (w2 > 0) t[2] = std::log(w2) - e2;
  const float m = std::max({t[0], t[1], t[2]});
  return -(m + std::log(std::exp(t[0] - m) + std::exp(t[1] - m) + std::exp(t[2] - m)));
}

}  // namespace

cv::Mat1b BackgroundCut::cut(const cv::Mat& image, const cv::Mat1f& evidence) const {
  const int w = image.cols, h = image.rows, n = w * h;
  const float alpha = static_cast<float>(std::clamp(params_.mix_alpha, 1e-6, 1.0 - 1e-6));
  const float uniform_nll = 3.f * std::log(256.f);
  const float wu = static_cast<float>(params_.fg_uniform_weight);
  const bool geometry = !evidence.empty();
  const float ws = static_cast<float>(geometry ? params_.shadow_weight : params_.shadow_weight_appearance_only);
  const float wc = geometry ? static_cast<float>(params_.change_weight) : 0.f;
  const float wg = geometry ? static_cast<float>(params_.geometry_weight) : 0.f;
  const bool seeding = fg_gmm_.empty() || wu >= 1.f;

  // Data terms: e_fg = -log p(I | fg); e_bg = -log of the background appearance
  // alpha p_global + (1 - alpha) p_pixel, mixed with the shadow model (ws) and, with geometry,
  // a changed colour (wc, uniform), then lowered by geometry_weight * evidence.
  std::vector<float> e_fg(n), e_bg(n), z(n);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    const cv::Vec3b* brow = mean8_.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      const cv::Vec3b c = row[x];
      const float e_app = negLogMix(alpha, model_.globalGmm().negLogLikelihood(c), 1.f - alpha, model_.pixelNegLogLikelihood(x, y, c));
      if (ws > 0 || wc > 0) {
        // Seeding cut (uniform foreground density): a shadow lies on the background's surface,
        // so where the geometry is confident of a nearer one (s below -0.5, none at -1) a
        // darkened background colour is no explanation; otherwise an object's dark side goes to
        // the shadow model and the foreground GMM seeded from this cut lacks its colours.
        const float wsp = seeding && geometry ? ws * std::clamp(2.f + 2.f * evidence(y, x), 0.f, 1.f) : ws;
        const float e_shadow = wsp > 0 ? shadowNegLogLikelihood(c, model_.mean()(y, x), model_.sigma()(y, x), params_) : 0.f;
        e_bg[i] = negLogMix3(1.f - wsp - wc, e_app, wsp, e_shadow, wc, uniform_nll);
      } else {
        e_bg[i] = e_app;
      }
      if (geometry) e_bg[i] -= wg * evidence(y, x);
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

void BackgroundCut::updateForegroundModel(const cv::Mat& image, const cv::Mat1b& mask, const cv::Mat1f& evidence,
                                          bool seeding) {
  // Foreground GMM (for the next frame), from the confident foreground: the mask eroded once,
  // without the pixels whose geometry says background (shadow colours must not teach it).
  const int w = image.cols, h = image.rows;
  cv::Mat1b confident;
  cv::erode(mask, confident, cv::Mat());
  if (!evidence.empty()) {
    confident.setTo(0, evidence > 0.f);
    if (seeding && params_.fg_seed_evidence > 0) {
      // What the geometry calls foreground seeds it too: dark object parts that the first cut
      // (uniform foreground density) gave to the shadow model are not left out of the model
      // (the region is eroded past the evidence windows' fattening at the object's edges).
      cv::Mat1b near_obj = evidence < static_cast<float>(-params_.fg_seed_evidence);
      cv::erode(near_obj, near_obj, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
      confident.setTo(255, near_obj);
    }
  }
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
