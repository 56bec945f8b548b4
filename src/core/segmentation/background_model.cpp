#include "fluid_in_video/segmentation/background_model.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace fiv {
namespace segmentation {

bool ColorGmm::fit(const cv::Mat& samples_in, int components, std::string* error) {
  cv::Mat samples = samples_in.reshape(1, static_cast<int>(samples_in.total() * samples_in.channels() / 3));
  samples.convertTo(samples, CV_32F);
  const int n = samples.rows;
  if (n < 4 * components || samples.cols != 3) {
    if (error) *error = "too few colour samples for the GMM";
    return false;
  }
  // k-means++ initialisation (cv::kmeans), then EM with full covariances: OpenCV's ml::EM gives
  // the same model but allocates per sample, much slower (docs/segmentation.md).
  cv::Mat labels, centers;
  // k-means++ draws from OpenCV's (thread's) global RNG: a fixed seed, so that a model does not
  // depend on what ran before it; the caller's RNG state is put back.
  const std::uint64_t saved_state = cv::theRNG().state;
  cv::theRNG().state = 0x5EED5EEDull;
  cv::kmeans(samples, components, labels, cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 10, 1.0), 1,
             cv::KMEANS_PP_CENTERS, centers);
  cv::theRNG().state = saved_state;
  const int k = components;
  std::vector<double> weight(k, 0);
  std::vector<cv::Vec3d> mean(k, cv::Vec3d(0, 0, 0));
  std::vector<cv::Matx33d> cov(k, cv::Matx33d::zeros());
  std::vector<double> resp(static_cast<std::size_t>(n) * k, 0.0);
  for (int i = 0; i < n; ++i) resp[static_cast<std::size_t>(i) * k + labels.at<int>(i)] = 1.0;
  std::vector<cv::Matx33d> inv(k);
  std::vector<double> lognorm(k);
  auto mStep = [&]() {
    for (int j = 0; j < k; ++j) {
      double sw = 0;
      cv::Vec3d m(0, 0, 0);
      for (int i = 0; i < n; ++i) {
        const double r = resp[static_cast<std::size_t>(i) * k + j];
        const float* x = samples.ptr<float>(i);
        sw += r;
        m += r * cv::Vec3d(x[0], x[1], x[2]);
      }
      if (sw < 1e-6) {  // empty component: re-seed on a sample
        const float* x = samples.ptr<float>((j * 7919) % n);
        mean[j] = cv::Vec3d(x[0], x[1], x[2]);
        cov[j] = cv::Matx33d::eye() * 100.0;
        weight[j] = 1e-6;
        continue;
      }
      m /= sw;
      cv::Matx33d c = cv::Matx33d::zeros();
      for (int i = 0; i < n; ++i) {
        const double r = resp[static_cast<std::size_t>(i) * k + j];
        if (r == 0) continue;
        const float* x = samples.ptr<float>(i);
        const cv::Vec3d d = cv::Vec3d(x[0], x[1], x[2]) - m;
        c += r * (d * d.t());
      }
      c *= 1.0 / sw;
      for (int q = 0; q < 3; ++q) c(q, q) += 4.0;  // >= 2 grey levels of spread: no degenerate component
      mean[j] = m;
      cov[j] = c;
      weight[j] = sw / n;
    }
    for (int j = 0; j < k; ++j) {
      inv[j] = cov[j].inv();
      lognorm[j] = std::log(std::max(weight[j], 1e-12)) - 0.5 * std::log(std::max(cv::determinant(cov[j]), 1e-12)) -
                   1.5 * std::log(2 * M_PI);
    }
  };
  auto logDensity = [&](const cv::Vec3d& x, std::vector<double>* terms) {
    double best = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < k; ++j) {
      const cv::Vec3d d = x - mean[j];
      (*terms)[j] = lognorm[j] - 0.5 * d.dot(inv[j] * d);
      best = std::max(best, (*terms)[j]);
    }
    double s = 0;
    for (int j = 0; j < k; ++j) s += std::exp((*terms)[j] - best);
    return best + std::log(s);
  };
  mStep();
  std::vector<double> terms(k);
  for (int it = 0; it < 15; ++it) {
    for (int i = 0; i < n; ++i) {
      const float* x = samples.ptr<float>(i);
      const double ll = logDensity(cv::Vec3d(x[0], x[1], x[2]), &terms);
      for (int j = 0; j < k; ++j) resp[static_cast<std::size_t>(i) * k + j] = std::exp(terms[j] - ll);
    }
    mStep();
  }
  table_.assign(32 * 32 * 32, 0.f);
  for (int a = 0; a < 32; ++a)
    for (int b = 0; b < 32; ++b)
      for (int c = 0; c < 32; ++c)
        table_[a << 10 | b << 5 | c] =
            static_cast<float>(-logDensity(cv::Vec3d(a * 8 + 3.5, b * 8 + 3.5, c * 8 + 3.5), &terms));
  return true;
}

std::string BackgroundModelParams::validate() const {
  std::ostringstream s;
  if (gmm_components < 1 || gmm_components > 32) s << "gmm_components must be in [1, 32]";
  else if (gmm_samples < 100) s << "gmm_samples must be >= 100";
  else if (!(min_sigma > 0)) s << "min_sigma must be > 0";
  return s.str();
}

BackgroundModel::BackgroundModel(const BackgroundModelParams& params) : params_(params) {}

bool BackgroundModel::addFrame(const cv::Mat& image, std::string* error) {
  if (image.type() != CV_8UC3 || image.empty()) {
    if (error) *error = "background frame must be a non-empty CV_8UC3 image";
    return false;
  }
  if (!frames_.empty() && image.size() != frames_[0].size()) {
    if (error) *error = "background frame size differs from the first one";
    return false;
  }
  frames_.push_back(image.clone());
  ready_ = false;
  return true;
}

bool BackgroundModel::finalize(std::string* error) {
  const std::string perr = params_.validate();
  if (!perr.empty()) {
    if (error) *error = "invalid parameters: " + perr;
    return false;
  }
  if (frames_.empty()) {
    if (error) *error = "no background frames";
    return false;
  }
  const cv::Size size = frames_[0].size();
  cv::Mat3f sum(size, cv::Vec3f(0, 0, 0)), sum2(size, cv::Vec3f(0, 0, 0));
  for (const cv::Mat& f : frames_) {
    cv::Mat3f ff;
    f.convertTo(ff, CV_32FC3);
    sum += ff;
    sum2 += ff.mul(ff);
  }
  const float n = static_cast<float>(frames_.size());
  mean_ = sum / n;
  sigma_ = cv::Mat3f(size);
  log_norm_ = cv::Mat3f(size);
  const float floor = static_cast<float>(params_.min_sigma);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const float m = mean_(y, x)[c];
        const float var = std::max(0.f, sum2(y, x)[c] / n - m * m);
        const float s = std::max(floor, std::sqrt(var));
        sigma_(y, x)[c] = s;
        log_norm_(y, x)[c] = std::log(s * std::sqrt(2.f * static_cast<float>(M_PI)));
      }
  // Global GMM from a deterministic sample of all frames.
  cv::RNG rng(12345);
  cv::Mat samples(params_.gmm_samples, 3, CV_64F);
  for (int i = 0; i < params_.gmm_samples; ++i) {
    const cv::Mat& f = frames_[rng.uniform(0, static_cast<int>(frames_.size()))];
    const cv::Vec3b c = f.at<cv::Vec3b>(rng.uniform(0, size.height), rng.uniform(0, size.width));
    for (int k = 0; k < 3; ++k) samples.at<double>(i, k) = c[k];
  }
  if (!gmm_.fit(samples, params_.gmm_components, error)) return false;
  ready_ = true;
  return true;
}

cv::Mat BackgroundModel::meanImage() const {
  cv::Mat out;
  mean_.convertTo(out, CV_8UC3);
  return out;
}

float BackgroundModel::pixelNegLogLikelihood(int x, int y, const cv::Vec3b& c) const {
  const cv::Vec3f& m = mean_(y, x);
  const cv::Vec3f& s = sigma_(y, x);
  const cv::Vec3f& ln = log_norm_(y, x);
  float e = 0;
  for (int k = 0; k < 3; ++k) {
    const float d = (c[k] - m[k]) / s[k];
    e += 0.5f * d * d + ln[k];
  }
  return e;
}

}  // namespace segmentation
}  // namespace fiv
