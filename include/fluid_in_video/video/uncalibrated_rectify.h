// Rectifying two cameras that have no calibration (no checkerboard), for fiv_make_bag
// --uncalibrated. The depth it gives is approximate: the focal length is assumed from a
// horizontal field of view, the principal point at the image centre, no lens distortion, and
// the scale comes from a baseline the user measured.
//   1. SIFT matches (ratio test) on the background frames (the empty scene, static), all frames'
//      matches pooled, the fundamental matrix by USAC (cv::findFundamentalMat, USAC_ACCURATE);
//   2. the rectifying homographies by cv::stereoRectifyUncalibrated (rows aligned);
//   3. stereoRectifyUncalibrated leaves the disparity's origin and scale free (it minimises the
//      disparities), so they are fixed from the matches' depths: the essential matrix of the
//      assumed intrinsics gives the relative pose (cv::recoverPose), the baseline its scale,
//      triangulation each inlier's depth Z, and the left homography gets the horizontal scale,
//      shear and offset (least squares; rows stay aligned) that make the rectified disparity f*B/Z.
// The rectified pair is then a pinhole pair with focal f, principal point at the centre and
// baseline B (camera_info K = P, right P[3] = -f*B).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace video {

struct UncalibratedParams {
  double hfov_deg = 60.0;       // deg, horizontal field of view of both cameras (assumed equal)
  double baseline = 0.0;        // m, distance between the camera centres (required)
  int max_features = 4000;      // SIFT keypoints per image
  double sift_contrast = 0.01;  // SIFT contrast threshold (OpenCV's default 0.04 finds few on plain walls)
  double ratio = 0.75;          // Lowe's ratio test
  double ransac_px = 1.0;       // px, USAC threshold of the fundamental matrix
  int min_inliers = 50;         // fewer: fail (textureless background, wrong pair)
  std::string validate() const;  // empty when usable
};

struct UncalibratedRectification {
  cv::Size size;                 // pixels, of both images (rectified images keep it)
  cv::Matx33d F;                 // fundamental matrix, x_right^T F x_left = 0
  cv::Matx33d H_left, H_right;   // raw pixel -> rectified pixel
  double focal = 0.0;            // px, of the rectified pair (from hfov_deg)
  double baseline = 0.0;         // m
  int matches = 0, inliers = 0;  // pooled matches, RANSAC inliers
  double vertical_rms = 0.0;     // px, row difference of the inliers after rectification
  double disparity_rms = 0.0;    // px, rectified disparity of the inliers vs f*B/Z
};

// From pairs of background frames (same size, 8-bit RGB or grey). False with the reason (too
// few inliers, a degenerate pose, a mirrored rectification) and *out untouched.
bool estimateUncalibratedRectification(const std::vector<cv::Mat>& left, const std::vector<cv::Mat>& right,
                                       const UncalibratedParams& params, UncalibratedRectification* out,
                                       std::string* error);

// One raw image through its homography (same size, bilinear, black outside).
cv::Mat rectifyUncalibrated(const cv::Mat& image, const cv::Matx33d& H);

}  // namespace video
}  // namespace fiv
