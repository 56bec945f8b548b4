// Appearance background model of paper §3.1 (per camera, ROS-free): per-pixel colour mean and
// standard deviation over the empty frames, and a global colour GMM of the background
// (k-means++ then EM, full covariances) tabulated on a 32^3 colour grid for speed.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace segmentation {

// Colour GMM tabulated as -log density (per unit colour volume, colours 0..255) on a 32^3 grid.
class ColorGmm {
 public:
  // Fits `components` Gaussians to the CV_32FC3 / CV_8UC3 samples (one per row or pixel);
  // false with *error when there are too few samples or EM fails.
  bool fit(const cv::Mat& samples, int components, std::string* error = nullptr);
  bool empty() const { return table_.empty(); }
  // -log p(colour), colour in 0..255 per channel.
  float negLogLikelihood(const cv::Vec3b& c) const { return table_[(c[0] >> 3) << 10 | (c[1] >> 3) << 5 | (c[2] >> 3)]; }

 private:
  std::vector<float> table_;
};

struct BackgroundModelParams {
  int gmm_components = 8;      // components of the global background colour GMM
  int gmm_samples = 6000;      // pixels sampled (over all background frames) to fit it
  double min_sigma = 4.0;      // grey levels: floor on the per-pixel standard deviation (sensor noise)
  std::string validate() const;
};

class BackgroundModel {
 public:
  explicit BackgroundModel(const BackgroundModelParams& params = BackgroundModelParams());
  // Accumulates one empty-scene frame (CV_8UC3, the same size every time); false with *error
  // for a wrong type or size.
  bool addFrame(const cv::Mat& image, std::string* error = nullptr);
  // Computes the statistics from the frames added so far (at least one).
  bool finalize(std::string* error = nullptr);
  bool ready() const { return ready_; }
  int frames() const { return static_cast<int>(frames_.size()); }

  const cv::Mat3f& mean() const { return mean_; }    // per pixel, per channel (grey levels)
  const cv::Mat3f& sigma() const { return sigma_; }  // per pixel, per channel, >= min_sigma
  cv::Mat meanImage() const;                          // CV_8UC3 rounded mean
  const ColorGmm& globalGmm() const { return gmm_; }
  // -log of the per-pixel (diagonal Gaussian) density of colour c at (x, y).
  float pixelNegLogLikelihood(int x, int y, const cv::Vec3b& c) const;

 private:
  BackgroundModelParams params_;
  std::vector<cv::Mat> frames_;
  cv::Mat3f mean_, sigma_;
  cv::Mat3f log_norm_;  // log(sigma sqrt(2 pi)) per channel
  ColorGmm gmm_;
  bool ready_ = false;
};

}  // namespace segmentation
}  // namespace fiv
