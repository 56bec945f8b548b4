// Calibration files: ROS camera_info YAML round trip, OpenCV stereo calibration rectified with
// cv::stereoRectify (rows align, disparity = f*B/z), multicam_room config.xml of real cameras.
#include "fluid_in_video/video/calibration.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>

using fiv::test::TempDir;
using namespace fiv::video;

namespace {

CameraCalibration exampleCamera() {
  CameraCalibration c;
  c.camera_name = "left";
  c.image_size = cv::Size(640, 480);
  c.K = cv::Matx33d(431.5, 0, 321.25, 0, 430.75, 239.5, 0, 0, 1);
  c.D = {-0.21, 0.05, 0.001, -0.0005, 0.0};
  c.R = cv::Matx33d::eye();
  c.P = cv::Matx34d(420, 0, 318, -42.0, 0, 420, 240, 0, 0, 0, 1, 0);
  return c;
}

// Writes an OpenCV stereoCalibrate-style file (x_right = R x_left + T).
void writeStereoFile(const std::string& path, const cv::Matx33d& K1, const cv::Mat& D1, const cv::Matx33d& K2,
                     const cv::Mat& D2, const cv::Matx33d& R, const cv::Vec3d& T, bool xml_names) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  fs << (xml_names ? "M1" : "K1") << cv::Mat(K1) << "D1" << D1 << (xml_names ? "M2" : "K2") << cv::Mat(K2) << "D2"
     << D2 << "R" << cv::Mat(R) << "T" << cv::Mat(T);
  if (xml_names) {
    fs << "imageSize" << std::vector<int>{640, 480};
  } else {
    fs << "image_width" << 640 << "image_height" << 480;
  }
}

}  // namespace

TEST(RosCameraYaml, RoundTripIsExact) {
  TempDir tmp;
  const CameraCalibration c = exampleCamera();
  std::string error;
  ASSERT_TRUE(writeRosCameraYaml(tmp / "left.yaml", c, &error)) << error;
  CameraCalibration back;
  ASSERT_TRUE(readRosCameraYaml(tmp / "left.yaml", &back, &error)) << error;
  EXPECT_EQ(back.image_size, c.image_size);
  EXPECT_EQ(back.camera_name, "left");
  EXPECT_EQ(back.distortion_model, "plumb_bob");
  ASSERT_EQ(back.D.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(back.D[i], c.D[i]);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(back.K.val[i], c.K.val[i]);
  for (int i = 0; i < 12; ++i) EXPECT_DOUBLE_EQ(back.P.val[i], c.P.val[i]);
}

TEST(RosCameraYaml, CameraCalibrationParsersStyleFile) {
  // As written by camera_calibration_parsers (no %YAML line, flow sequences).
  TempDir tmp;
  std::ofstream(tmp / "c.yaml") << "image_width: 320\nimage_height: 240\ncamera_name: narrow_stereo/right\n"
                                   "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [300, 0, 160, 0, 301, 120, 0, 0, 1]\n"
                                   "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
                                   "  data: [0, 0, 0, 0, 0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n"
                                   "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
                                   "  data: [300, 0, 160, -36, 0, 300, 120, 0, 0, 0, 1, 0]\n";
  CameraCalibration c;
  std::string error;
  ASSERT_TRUE(readRosCameraYaml(tmp / "c.yaml", &c, &error)) << error;
  EXPECT_EQ(c.image_size, cv::Size(320, 240));
  EXPECT_DOUBLE_EQ(c.K(1, 1), 301.0);
  EXPECT_DOUBLE_EQ(-c.P(0, 3) / c.P(0, 0), 0.12);  // baseline
}

TEST(RosCameraYaml, ClearErrors) {
  TempDir tmp;
  CameraCalibration c;
  std::string error;
  EXPECT_FALSE(readRosCameraYaml(tmp / "missing.yaml", &c, &error));
  EXPECT_NE(error.find("cannot read"), std::string::npos) << error;
  std::ofstream(tmp / "garbage.yaml") << "image_width: [unclosed\n  : : :\n";
  EXPECT_FALSE(readRosCameraYaml(tmp / "garbage.yaml", &c, &error));
  EXPECT_FALSE(error.empty());
  std::ofstream(tmp / "nok.yaml") << "image_width: 320\nimage_height: 240\ncamera_matrix:\n  rows: 2\n  cols: 2\n"
                                     "  data: [1, 0, 0, 1]\n";
  EXPECT_FALSE(readRosCameraYaml(tmp / "nok.yaml", &c, &error));
  EXPECT_NE(error.find("camera_matrix"), std::string::npos) << error;
}

class StereoFile : public ::testing::TestWithParam<bool> {};

TEST_P(StereoFile, RectificationAlignsRowsAndGivesMetricDisparity) {
  const bool xml = GetParam();
  TempDir tmp;
  const cv::Matx33d K1(500, 0, 322, 0, 502, 238, 0, 0, 1), K2(505, 0, 318, 0, 504, 243, 0, 0, 1);
  const cv::Mat D1 = (cv::Mat_<double>(1, 5) << -0.2, 0.04, 0.001, 0.0, 0.0);
  const cv::Mat D2 = (cv::Mat_<double>(1, 5) << -0.18, 0.03, 0.0, 0.001, 0.0);
  cv::Mat Rm;
  cv::Rodrigues(cv::Vec3d(0.01, -0.03, 0.005), Rm);
  const cv::Matx33d R(Rm);
  const cv::Vec3d T_mm(-120.0, 2.0, 1.5);  // right camera ~12 cm to the right, in mm
  const std::string path = tmp / (xml ? "stereo.xml" : "stereo.yml");
  writeStereoFile(path, K1, D1, K2, D2, R, T_mm, xml);

  StereoRectifyParams params;
  params.translation_scale = 0.001;
  StereoCalibration s;
  std::string error;
  ASSERT_TRUE(readOpenCvStereoCalibration(path, params, &s, &error)) << error;
  const double B = cv::norm(T_mm) * 0.001;
  EXPECT_NEAR(s.baseline, B, 1e-12);
  const double f = s.left.P(0, 0);
  EXPECT_NEAR(s.right.P(0, 0), f, 1e-9);
  EXPECT_NEAR(s.right.P(0, 3), -f * B, 1e-9 * f);
  EXPECT_TRUE(s.left.validate().empty()) << s.left.validate();

  // Points in front of the left camera: after undistortion + rectification with the camera_info
  // R and P, both images put them on the same row and the disparity is f*B/z_rectified.
  const cv::Mat rvec_l = cv::Mat::zeros(3, 1, CV_64F), tvec_l = cv::Mat::zeros(3, 1, CV_64F);
  cv::Mat rvec_r;
  cv::Rodrigues(cv::Mat(R), rvec_r);
  double worst_dy = 0.0, worst_disp = 0.0;
  for (double z : {0.8, 2.0, 5.0})
    for (double x : {-0.4, 0.0, 0.3})
      for (double y : {-0.25, 0.1}) {
        const std::vector<cv::Point3d> X = {cv::Point3d(x * z, y * z, z)};
        std::vector<cv::Point2d> pl, pr, rl, rr;
        cv::projectPoints(X, rvec_l, tvec_l, cv::Mat(K1), D1, pl);
        cv::projectPoints(X, rvec_r, cv::Mat(T_mm * 0.001), cv::Mat(K2), D2, pr);
        cv::undistortPoints(pl, rl, cv::Mat(K1), D1, cv::Mat(s.left.R), cv::Mat(s.left.P));
        cv::undistortPoints(pr, rr, cv::Mat(K2), D2, cv::Mat(s.right.R), cv::Mat(s.right.P));
        const cv::Vec3d Xr = s.left.R * cv::Vec3d(X[0].x, X[0].y, X[0].z);  // rectified left frame
        worst_dy = std::max(worst_dy, std::abs(rl[0].y - rr[0].y));
        worst_disp = std::max(worst_disp, std::abs((rl[0].x - rr[0].x) - f * B / Xr[2]));
      }
  // undistortPoints iterates (5 rounds by default): a few hundredths of a pixel.
  EXPECT_LT(worst_dy, 0.05);
  EXPECT_LT(worst_disp, 0.05);
}

INSTANTIATE_TEST_SUITE_P(YamlAndXml, StereoFile, ::testing::Values(false, true));

TEST(StereoFileErrors, MissingFieldsAndBadBaseline) {
  TempDir tmp;
  StereoCalibration s;
  std::string error;
  EXPECT_FALSE(readOpenCvStereoCalibration(tmp / "none.yml", StereoRectifyParams(), &s, &error));
  {
    cv::FileStorage fs(tmp / "noT.yml", cv::FileStorage::WRITE);
    fs << "K1" << cv::Mat::eye(3, 3, CV_64F) << "K2" << cv::Mat::eye(3, 3, CV_64F) << "D1" << cv::Mat::zeros(1, 5, CV_64F)
       << "D2" << cv::Mat::zeros(1, 5, CV_64F) << "R" << cv::Mat::eye(3, 3, CV_64F) << "image_width" << 64
       << "image_height" << 48;
  }
  EXPECT_FALSE(readOpenCvStereoCalibration(tmp / "noT.yml", StereoRectifyParams(), &s, &error));
  EXPECT_NE(error.find("T"), std::string::npos) << error;
  {
    cv::FileStorage fs(tmp / "zeroT.yml", cv::FileStorage::WRITE);
    fs << "K1" << cv::Mat::eye(3, 3, CV_64F) << "K2" << cv::Mat::eye(3, 3, CV_64F) << "D1" << cv::Mat::zeros(1, 5, CV_64F)
       << "D2" << cv::Mat::zeros(1, 5, CV_64F) << "R" << cv::Mat::eye(3, 3, CV_64F) << "T" << cv::Mat::zeros(3, 1, CV_64F)
       << "image_width" << 64 << "image_height" << 48;
  }
  EXPECT_FALSE(readOpenCvStereoCalibration(tmp / "zeroT.yml", StereoRectifyParams(), &s, &error));
  EXPECT_NE(error.find("baseline"), std::string::npos) << error;
}

// Real calibration: ../shared/data/multicam_room, four cameras in the corners of a room, the
// world frame on a checkerboard lying on the floor (8x6 inner corners, 115 mm squares).
TEST(MulticamRoom, FourCamerasParseWithPlausibleCentres) {
  const std::string root = std::string(FIV_SHARED_DATA_DIR) + "/multicam_room";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "no shared data at " << root;
  std::vector<MulticamCamera> cams(4);
  std::string error;
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(readMulticamConfig(root + "/cam" + std::to_string(i + 1) + "/config.xml", 0.001, &cams[i], &error))
        << error;
  const cv::Vec3d board_centre(3.5 * 0.115, 2.5 * 0.115, 0.0);
  double height_sign = 0;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d c = cams[i].centre();
    // The calibration's z points into the floor: cameras stand 1.2-2.5 m above it.
    EXPECT_GT(-c[2], 1.2) << "cam" << i + 1;
    EXPECT_LT(-c[2], 2.5) << "cam" << i + 1;
    height_sign += c[2];
    // Each camera looks at the board (optical axis within 30 degrees of it).
    const cv::Vec3d axis = cams[i].R_cw.t() * cv::Vec3d(0, 0, 1);
    const cv::Vec3d to_board = cv::normalize(board_centre - c);
    EXPECT_LT(std::acos(axis.dot(to_board)) * 180.0 / M_PI, 30.0) << "cam" << i + 1;
    for (int j = 0; j < i; ++j) {
      const double d = cv::norm(c - cams[j].centre());
      EXPECT_GT(d, 2.0) << "cam" << i + 1 << " - cam" << j + 1;  // a room's corners, metres apart
      EXPECT_LT(d, 10.0) << "cam" << i + 1 << " - cam" << j + 1;
    }
  }
  EXPECT_LT(height_sign, 0.0);
}

TEST(MulticamRoom, CheckerboardReprojectsOntoDetectedCorners) {
  const std::string root = std::string(FIV_SHARED_DATA_DIR) + "/multicam_room";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "no shared data at " << root;
  std::vector<cv::Point3d> board;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 8; ++i) board.emplace_back(i * 115.0, j * 115.0, 0.0);  // mm, like the Translation
  int detected = 0;
  for (int cam = 1; cam <= 4; ++cam) {
    const std::string dir = root + "/cam" + std::to_string(cam);
    MulticamCamera c;
    std::string error;
    ASSERT_TRUE(readMulticamConfig(dir + "/config.xml", 1.0, &c, &error)) << error;
    cv::VideoCapture cap(dir + "/checkerboard.avi");
    cv::Mat frame, gray, big;
    ASSERT_TRUE(cap.read(frame)) << dir;
    std::vector<cv::Point2d> projected;
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(c.R_cw), rvec);
    cv::projectPoints(board, rvec, cv::Mat(c.t_cw), cv::Mat(c.intrinsics.K), c.intrinsics.D, projected);
    for (const auto& p : projected) {  // the board is in view of every camera
      EXPECT_GT(p.x, 0);
      EXPECT_LT(p.x, frame.cols);
      EXPECT_GT(p.y, 0);
      EXPECT_LT(p.y, frame.rows);
    }
    // The board is small in these wide views: detect on a 2x upsampled image.
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    cv::resize(gray, big, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(big, cv::Size(8, 6), corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
      continue;
    ++detected;
    double sum = 0.0;  // corner order is ambiguous (board symmetry): nearest detected corner
    for (const auto& p : projected) {
      double best = 1e9;
      for (const auto& q : corners) best = std::min(best, std::hypot(p.x - q.x / 2.0, p.y - q.y / 2.0));
      sum += best;
    }
    // The calibration is a student's and approximate: measured 5.5 px mean on cam3.
    EXPECT_LT(sum / projected.size(), 8.0) << "cam" << cam;
  }
  EXPECT_GE(detected, 1) << "the checkerboard was found in no camera";
}
