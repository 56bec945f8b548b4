#include "fluid_in_video/stereo/evaluation.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace fiv {
namespace stereo {

bool loadMiddleburyScene(const std::string& dir, MiddleburyScene* scene, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  std::ifstream info(dir + "/info.txt");
  double scale = 0;
  if (!(info >> scale >> scene->max_disparity) || scale <= 0) return fail("cannot read " + dir + "/info.txt");
  scene->left = cv::imread(dir + "/imL.png", cv::IMREAD_COLOR);
  scene->right = cv::imread(dir + "/imR.png", cv::IMREAD_COLOR);
  const cv::Mat gt = cv::imread(dir + "/groundtruth.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat nonocc = cv::imread(dir + "/nonocc.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat all = cv::imread(dir + "/all.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat disc = cv::imread(dir + "/disc.png", cv::IMREAD_GRAYSCALE);
  if (scene->left.empty() || scene->right.empty() || gt.empty() || nonocc.empty() || all.empty() || disc.empty()) {
    return fail("missing image in " + dir);
  }
  scene->ground_truth = cv::Mat1f(gt.size());
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      const int v = gt.at<unsigned char>(y, x);
      scene->ground_truth(y, x) = v == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(v / scale);
    }
  }
  scene->nonocc = nonocc == 255;
  scene->all = all == 255;
  scene->disc = disc == 255;
  const std::size_t slash = dir.find_last_of('/');
  scene->name = slash == std::string::npos ? dir : dir.substr(slash + 1);
  return true;
}

double badPixelPercent(const cv::Mat1f& disparity, const cv::Mat1f& ground_truth, const cv::Mat1b& eval_mask,
                       double threshold) {
  long evaluated = 0, bad = 0;
  for (int y = 0; y < eval_mask.rows; ++y) {
    for (int x = 0; x < eval_mask.cols; ++x) {
      if (!eval_mask(y, x)) continue;
      const float g = ground_truth(y, x);
      if (!std::isfinite(g)) continue;
      ++evaluated;
      const float d = disparity(y, x);
      if (!std::isfinite(d) || std::abs(d - g) > threshold) ++bad;
    }
  }
  return evaluated == 0 ? 0.0 : 100.0 * bad / evaluated;
}

BadPixelScore scoreMiddlebury(const cv::Mat1f& disparity, const MiddleburyScene& scene, double threshold) {
  BadPixelScore s;
  s.nonocc = badPixelPercent(disparity, scene.ground_truth, scene.nonocc, threshold);
  s.all = badPixelPercent(disparity, scene.ground_truth, scene.all, threshold);
  s.disc = badPixelPercent(disparity, scene.ground_truth, scene.disc, threshold);
  return s;
}

cv::Mat1f computeSgbm(const cv::Mat& left, const cv::Mat& right, const SgbmParams& p) {
  const int num = ((p.num_disparities + 15) / 16) * 16;
  const int cn = left.channels();
  const int area = p.block_size * p.block_size;
  auto sgbm = cv::StereoSGBM::create(p.min_disparity, num, p.block_size, p.p1_per_pixel * cn * area,
                                     p.p2_per_pixel * cn * area, p.disp12_max_diff, 0, p.uniqueness_ratio,
                                     p.speckle_window, p.speckle_range,
                                     p.full_dp ? cv::StereoSGBM::MODE_HH : cv::StereoSGBM::MODE_SGBM);
  cv::Mat raw;
  sgbm->compute(left, right, raw);
  cv::Mat1f out(raw.size());
  const int invalid = (p.min_disparity - 1) * 16;
  for (int y = 0; y < raw.rows; ++y) {
    for (int x = 0; x < raw.cols; ++x) {
      const short v = raw.at<short>(y, x);
      out(y, x) = v <= invalid ? std::numeric_limits<float>::quiet_NaN() : v / 16.0f;
    }
  }
  return out;
}

bool writePfm(const std::string& path, const cv::Mat1f& image) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  std::fprintf(f, "Pf\n%d %d\n-1\n", image.cols, image.rows);
  for (int y = image.rows - 1; y >= 0; --y) {
    for (int x = 0; x < image.cols; ++x) {
      float v = image(y, x);
      if (!std::isfinite(v)) v = std::numeric_limits<float>::infinity();
      std::fwrite(&v, sizeof(float), 1, f);
    }
  }
  return std::fclose(f) == 0;
}

}  // namespace stereo
}  // namespace fiv
