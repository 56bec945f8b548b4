#include "fluid_in_video/stereo/evaluation.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
  const std::size_t slash = dir.find_last_of('/');
  scene->name = slash == std::string::npos ? dir : dir.substr(slash + 1);
  std::ifstream info(dir + "/info.txt");
  if (!info) return loadMiddlebury2006Pair(dir, scene->name, scene, error);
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
  return true;
}

bool loadMiddlebury2006Pair(const std::string& dir, const std::string& base, MiddleburyScene* scene,
                            std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  auto readColour = [&](const std::string& stem) {  // .png, else .jpg (no imread warning for the absent one)
    const std::string png = dir + "/" + stem + ".png";
    return cv::imread(std::ifstream(png) ? png : dir + "/" + stem + ".jpg", cv::IMREAD_COLOR);
  };
  scene->name = base;
  scene->left = readColour(base + "L");
  scene->right = readColour(base + "R");
  const cv::Mat gt = cv::imread(dir + "/" + base + "GT.png", cv::IMREAD_GRAYSCALE);
  if (scene->left.empty() || scene->right.empty() || gt.empty()) {
    return fail("no info.txt and no " + base + "{L,R}.{png,jpg} + " + base + "GT.png in " + dir);
  }
  if (gt.size() != scene->left.size() || scene->right.size() != scene->left.size()) {
    return fail("image and ground-truth sizes differ in " + dir);
  }
  // Middlebury 2006 convention: full-size ground truth holds the disparity itself (half /
  // third size: disparity x 2 / x 3 is not used here); checked on aloe against OpenCV SGBM,
  // median ratio 1.001. 0 = unknown (occluded or not reconstructed).
  double gt_max = 0;
  cv::minMaxLoc(gt, nullptr, &gt_max);
  scene->max_disparity = static_cast<int>(std::ceil((gt_max + 1) / 16.0) * 16) - 1;  // labels: next multiple of 16
  scene->ground_truth = cv::Mat1f(gt.size(), std::numeric_limits<float>::quiet_NaN());
  scene->all = cv::Mat1b(gt.size(), 0);
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const int v = gt.at<unsigned char>(y, x);
      if (v == 0) continue;
      scene->ground_truth(y, x) = static_cast<float>(v);
      scene->all(y, x) = 255;
    }
  // Only the left ground truth exists: its unknown pixels already include the occlusions, so
  // nonocc = all = known. disc as Middlebury v2 derives it: known pixels within a 9x9 window
  // of a 4-neighbour ground-truth jump of more than 2 px.
  scene->nonocc = scene->all.clone();
  cv::Mat1b jump(gt.size(), 0);
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const float g = scene->ground_truth(y, x);
      if (!std::isfinite(g)) continue;
      if (x + 1 < gt.cols && std::isfinite(scene->ground_truth(y, x + 1)) && std::abs(scene->ground_truth(y, x + 1) - g) > 2)
        jump(y, x) = jump(y, x + 1) = 255;
      if (y + 1 < gt.rows && std::isfinite(scene->ground_truth(y + 1, x)) && std::abs(scene->ground_truth(y + 1, x) - g) > 2)
        jump(y, x) = jump(y + 1, x) = 255;
    }
  cv::dilate(jump, scene->disc, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  scene->disc &= scene->all;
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

OpenCvSgbmParams strongSgbmParams(int num_disparities) {
  OpenCvSgbmParams p;
  p.num_disparities = num_disparities;
  p.block_size = 3;
  p.full_dp = true;
  return p;
}

OpenCvSgbmParams stereoImageProcSgbmParams(int num_disparities) {
  OpenCvSgbmParams p;
  p.num_disparities = num_disparities;
  p.block_size = 5;
  p.p1 = 200;
  p.p2 = 800;
  p.pre_filter_cap = 31;
  p.grey = true;
  return p;
}

cv::Mat1f computeSgbm(const cv::Mat& left, const cv::Mat& right, const OpenCvSgbmParams& p) {
  const int num = ((p.num_disparities + 15) / 16) * 16;
  cv::Mat l = left, r = right;
  if (p.grey && left.channels() == 3) {
    cv::cvtColor(left, l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, r, cv::COLOR_BGR2GRAY);
  }
  const int cn = l.channels();
  const int area = p.block_size * p.block_size;
  auto sgbm = cv::StereoSGBM::create(p.min_disparity, num, p.block_size, p.p1 > 0 ? p.p1 : p.p1_per_pixel * cn * area,
                                     p.p2 > 0 ? p.p2 : p.p2_per_pixel * cn * area, p.disp12_max_diff,
                                     p.pre_filter_cap, p.uniqueness_ratio, p.speckle_window, p.speckle_range,
                                     p.full_dp ? cv::StereoSGBM::MODE_HH
                                               : (p.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM));
  cv::Mat raw;
  sgbm->compute(l, r, raw);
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
