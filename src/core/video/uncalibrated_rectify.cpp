#include "fluid_in_video/video/uncalibrated_rectify.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace fiv {
namespace video {

std::string UncalibratedParams::validate() const {
  if (!(hfov_deg > 1.0 && hfov_deg < 179.0)) return "hfov_deg must be in (1, 179) degrees";
  if (!(baseline > 0.0)) return "baseline must be > 0 m (measure the distance between the cameras)";
  if (max_features < 100) return "max_features must be >= 100";
  if (!(sift_contrast > 0.0)) return "sift_contrast must be > 0";
  if (!(ratio > 0.0 && ratio < 1.0)) return "ratio must be in (0, 1)";
  if (!(ransac_px > 0.0)) return "ransac_px must be > 0";
  if (min_inliers < 8) return "min_inliers must be >= 8";
  return "";
}

namespace {

cv::Mat grey(const cv::Mat& m) {
  if (m.channels() == 1) return m;
  cv::Mat g;
  cv::cvtColor(m, g, m.channels() == 4 ? cv::COLOR_RGBA2GRAY : cv::COLOR_RGB2GRAY);
  return g;
}

std::vector<cv::Point2d> warpPoints(const cv::Matx33d& H, const std::vector<cv::Point2d>& p) {
  std::vector<cv::Point2d> out;
  cv::perspectiveTransform(p, out, cv::Mat(H));
  return out;
}

}  // namespace

bool estimateUncalibratedRectification(const std::vector<cv::Mat>& left, const std::vector<cv::Mat>& right,
                                       const UncalibratedParams& p, UncalibratedRectification* out,
                                       std::string* error) {
  const std::string bad = p.validate();
  if (!bad.empty()) return *error = bad, false;
  if (left.empty() || left.size() != right.size()) return *error = "need as many left as right background frames (>= 1)", false;
  const cv::Size size = left[0].size();
  // 1. Matches pooled over the background frames, then F by RANSAC.
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(p.max_features, 3, p.sift_contrast);
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<cv::Point2d> pl, pr;
  for (size_t i = 0; i < left.size(); ++i) {
    if (left[i].size() != size || right[i].size() != size) return *error = "background frames differ in size", false;
    std::vector<cv::KeyPoint> kl, kr;
    cv::Mat dl, dr;
    sift->detectAndCompute(grey(left[i]), cv::noArray(), kl, dl);
    sift->detectAndCompute(grey(right[i]), cv::noArray(), kr, dr);
    if (dl.empty() || dr.empty()) continue;
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(dl, dr, knn, 2);
    for (const auto& m : knn)
      if (m.size() == 2 && m[0].distance < p.ratio * m[1].distance) {
        pl.emplace_back(kl[m[0].queryIdx].pt);
        pr.emplace_back(kr[m[0].trainIdx].pt);
      }
  }
  if (static_cast<int>(pl.size()) < p.min_inliers)
    return *error = "only " + std::to_string(pl.size()) + " feature matches on the background frames (need " +
                    std::to_string(p.min_inliers) + "): too little texture, or not the same scene",
           false;
  std::vector<uchar> mask;
    // USAC with local optimisation and the plane-degeneracy test: plain FM_RANSAC returned an F off
  // by a few degrees of epipole on floor-and-wall backgrounds (docs/bagtools.md).
  const cv::Mat F = cv::findFundamentalMat(pl, pr, cv::USAC_ACCURATE, p.ransac_px, 0.999, mask);
  std::vector<cv::Point2d> il, ir;
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) il.push_back(pl[i]), ir.push_back(pr[i]);
  if (F.rows != 3 || static_cast<int>(il.size()) < p.min_inliers)
    return *error = "the fundamental matrix has only " + std::to_string(il.size()) + " inliers of " +
                    std::to_string(pl.size()) + " matches (need " + std::to_string(p.min_inliers) + ")",
           false;
  // 2. Rows aligned.
  cv::Mat H1, H2;
  if (!cv::stereoRectifyUncalibrated(il, ir, F, size, H1, H2, 5.0))
    return *error = "cv::stereoRectifyUncalibrated failed (epipole inside the image?)", false;
  // 3. Depth of each inlier from the pose of the assumed intrinsics, scaled by the baseline.
  const double f = 0.5 * size.width / std::tan(0.5 * p.hfov_deg * M_PI / 180.0);
  const cv::Matx33d K(f, 0, 0.5 * (size.width - 1), 0, f, 0.5 * (size.height - 1), 0, 0, 1);
  const cv::Mat E = cv::Mat(K.t()) * F * cv::Mat(K);
  cv::Mat R, t, pose_mask;
  if (cv::recoverPose(E, il, ir, cv::Mat(K), R, t, pose_mask) < p.min_inliers)
    return *error = "no camera pose fits the matches with the assumed field of view", false;
  cv::Mat P1 = cv::Mat::zeros(3, 4, CV_64F), P2(3, 4, CV_64F);
  cv::Mat(K).copyTo(P1.colRange(0, 3));
  cv::Mat Rt(3, 4, CV_64F);
  R.copyTo(Rt.colRange(0, 3));
  cv::Mat(t * p.baseline / cv::norm(t)).copyTo(Rt.col(3));
  P2 = cv::Mat(K) * Rt;
  cv::Mat X;
  cv::triangulatePoints(P1, P2, il, ir, X);
  X.convertTo(X, CV_64F);
  const cv::Matx33d HL(H1), HR(H2);
  const std::vector<cv::Point2d> rl = warpPoints(HL, il), rr = warpPoints(HR, ir);
  // Least squares s * x_left' + k * y_left' + o = x_right' + f B / Z over the points in front of
  // both cameras (stereoRectifyUncalibrated's own correction of the left image is such a shear).
  cv::Mat A(0, 3, CV_64F), b(0, 1, CV_64F);
  std::vector<double> expected;
  std::vector<int> used;
  for (int i = 0; i < X.cols; ++i) {
    const double w = X.at<double>(3, i), Z = X.at<double>(2, i) / w;
    if (!pose_mask.at<uchar>(i) || !(Z > 0) || !std::isfinite(Z)) continue;
    const double d = f * p.baseline / Z;
    A.push_back(cv::Mat(cv::Matx13d(rl[i].x, rl[i].y, 1.0)));
    b.push_back(rr[i].x + d);
    expected.push_back(d);
    used.push_back(i);
  }
  if (static_cast<int>(used.size()) < p.min_inliers)
    return *error = "only " + std::to_string(used.size()) + " matches lie in front of both cameras", false;
  cv::Mat so;
  cv::solve(A, b, so, cv::DECOMP_SVD);
  const double s = so.at<double>(0), k = so.at<double>(1), o = so.at<double>(2);
  if (!(s > 0)) return *error = "the rectification mirrors the left image (are left and right swapped?)", false;
  const cv::Matx33d fix(s, k, o, 0, 1, 0, 0, 0, 1);
  UncalibratedRectification r;
  r.size = size;
  r.F = cv::Matx33d(F);
  r.H_left = fix * HL;
  r.H_right = HR;
  r.focal = f;
  r.baseline = p.baseline;
  r.matches = static_cast<int>(pl.size());
  r.inliers = static_cast<int>(il.size());
  double sv = 0, sd = 0;
  for (size_t j = 0; j < used.size(); ++j) {
    const int i = used[j];
    const double xl = s * rl[i].x + k * rl[i].y + o;
    sv += (rl[i].y - rr[i].y) * (rl[i].y - rr[i].y);
    sd += (xl - rr[i].x - expected[j]) * (xl - rr[i].x - expected[j]);
  }
  r.vertical_rms = std::sqrt(sv / used.size());
  r.disparity_rms = std::sqrt(sd / used.size());
  *out = r;
  return true;
}

cv::Mat rectifyUncalibrated(const cv::Mat& image, const cv::Matx33d& H) {
  cv::Mat out;
  cv::warpPerspective(image, out, cv::Mat(H), image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace video
}  // namespace fiv
