// Camera calibration files for the bag makers, ROS-free (parsed with cv::FileStorage):
//  - ROS camera_info YAML, the camera_calibration_parsers format (image_width, image_height,
//    camera_name, camera_matrix, distortion_model, distortion_coefficients,
//    rectification_matrix, projection_matrix);
//  - an OpenCV stereoCalibrate-style YAML/XML (K1 D1 K2 D2 R T + image size), rectified here
//    with cv::stereoRectify so that image_proc/rectify yields a rectified pair;
//  - the multi-camera config.xml of ../shared/data/multicam_room (CameraMatrix,
//    DistortionCoeffs, Rotation as a Rodrigues vector and Translation, world -> camera).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace video {

// One camera in the terms of sensor_msgs/CameraInfo (row-major matrices, OpenCV conventions).
struct CameraCalibration {
  std::string camera_name;
  cv::Size image_size;                     // pixels
  cv::Matx33d K = cv::Matx33d::eye();      // intrinsics (pixels)
  std::string distortion_model = "plumb_bob";
  std::vector<double> D;                   // k1 k2 p1 p2 k3 [k4 k5 k6] (plumb_bob / rational_polynomial)
  cv::Matx33d R = cv::Matx33d::eye();      // rectification rotation (raw camera -> rectified)
  cv::Matx34d P = cv::Matx34d::zeros();    // rectified projection (pixels); P(0,3) = -fx*B on the right camera

  // Empty when usable: positive focal lengths, a size, a distortion count that fits the model,
  // P with a positive fx.
  std::string validate() const;
};

// Reads a ROS camera_info YAML (camera_calibration_parsers format). A file without P gets
// P = [K | 0]; a file without R gets identity. False with the reason on a missing file,
// a YAML that does not parse, or a missing / malformed image size or camera_matrix.
bool readRosCameraYaml(const std::string& path, CameraCalibration* camera, std::string* error);

// Writes the same format (round trip of readRosCameraYaml).
bool writeRosCameraYaml(const std::string& path, const CameraCalibration& camera, std::string* error);

struct StereoRectifyParams {
  double alpha = 0.0;              // cv::stereoRectify free scaling: 0 = only valid pixels, 1 = all source pixels
  double translation_scale = 1.0;  // multiplies T to get metres (0.001 when T is in mm)
  bool zero_disparity = true;      // CALIB_ZERO_DISPARITY: same principal point in both rectified images
  std::string validate() const;
};

struct StereoCalibration {
  CameraCalibration left, right;   // with rectified R, P from cv::stereoRectify
  cv::Matx33d R = cv::Matx33d::eye();  // right camera from left camera rotation (OpenCV stereoCalibrate)
  cv::Vec3d T;                         // metres, x_right = R x_left + T
  double baseline = 0.0;               // metres, |T| (right camera at +baseline along the rectified left x)
};

// Reads an OpenCV FileStorage (YAML or XML) with K1 D1 K2 D2 R T (also accepted: M1/M2 for K,
// cameraMatrix1/2, distCoeffs1/2) and the image size as image_width + image_height, or
// imageSize / image_size ([w, h]). Computes rectification with cv::stereoRectify. False with
// the reason when the file is missing, does not parse, lacks a field, or |T| is 0.
bool readOpenCvStereoCalibration(const std::string& path, const StereoRectifyParams& params,
                                 StereoCalibration* stereo, std::string* error);

// Rectifies an already-parsed pair (K, D of both cameras, R, T in metres, size).
bool rectifyStereo(const CameraCalibration& left_raw, const CameraCalibration& right_raw, const cv::Matx33d& R,
                   const cv::Vec3d& T_m, const StereoRectifyParams& params, StereoCalibration* stereo,
                   std::string* error);

// One camera of a calibrated multi-camera rig: x_cam = R_cw * x_world + t_cw.
struct MulticamCamera {
  CameraCalibration intrinsics;   // R = identity, P = [K | 0]; image_size set by the caller (from the video)
  cv::Matx33d R_cw = cv::Matx33d::eye();
  cv::Vec3d t_cw;                 // metres
  cv::Vec3d centre() const;       // camera centre in world coordinates (metres), -R_cw^T t_cw
};

// Reads a multicam_room-style config.xml: CameraMatrix (3x3), DistortionCoeffs (5),
// Rotation (Rodrigues 3x1), Translation (3x1, times translation_scale to metres; the dataset
// is in mm, so 0.001). False with the reason when missing, unparsable or incomplete.
bool readMulticamConfig(const std::string& path, double translation_scale, MulticamCamera* camera,
                        std::string* error);

}  // namespace video
}  // namespace fiv
