#include "fluid_in_video/video/calibration.h"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace fiv {
namespace video {

namespace {

// Opens a FileStorage from a file; ROS YAML files have no "%YAML:1.0" line, which OpenCV's
// parser requires, so one is added in memory.
bool openStorage(const std::string& path, cv::FileStorage* fs, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot read calibration file " + path;
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) {
    *error = "calibration file is empty: " + path;
    return false;
  }
  int flags = cv::FileStorage::READ | cv::FileStorage::MEMORY;
  if (text[first] == '<') {
    flags |= cv::FileStorage::FORMAT_XML;
  } else {
    flags |= cv::FileStorage::FORMAT_YAML;
    if (text.compare(first, 6, "%YAML:") != 0) {
      if (text.compare(first, 5, "%YAML") == 0) text.erase(first, text.find('\n', first) - first);
      text = "%YAML:1.0\n---\n" + text;
    }
  }
  try {
    if (!fs->open(text, flags)) {
      *error = "calibration file does not parse: " + path;
      return false;
    }
  } catch (const cv::Exception& e) {
    *error = "calibration file does not parse: " + path + " (" + e.what() + ")";
    return false;
  }
  return true;
}

// A matrix as an OpenCV matrix node, a ROS {rows, cols, data} map or a plain sequence.
bool readMatrix(const cv::FileNode& node, cv::Mat* out) {
  if (node.empty() || node.isNone()) return false;
  try {
    if (node.isSeq()) {
      std::vector<double> v;
      node >> v;
      if (v.empty()) return false;
      *out = cv::Mat(v, true).reshape(1, 1);
      return true;
    }
    if (node.isMap()) {
      cv::Mat m;
      if (!node["type_id"].empty() || !node["dt"].empty()) node >> m;
      if (m.empty() && node["data"].isSeq()) {
        std::vector<double> v;
        node["data"] >> v;
        int rows = node["rows"].empty() ? 1 : static_cast<int>(node["rows"]);
        if (rows <= 0 || v.size() % rows != 0) return false;
        m = cv::Mat(v, true).reshape(1, rows);
      }
      if (m.empty()) return false;
      m.convertTo(*out, CV_64F);
      return true;
    }
  } catch (const cv::Exception&) {
    return false;
  }
  return false;
}

bool readMatrixSized(const cv::FileNode& node, int rows, int cols, cv::Mat* out) {
  cv::Mat m;
  if (!readMatrix(node, &m) || static_cast<int>(m.total()) != rows * cols) return false;
  *out = m.reshape(1, rows).clone();
  return true;
}

cv::FileNode firstOf(const cv::FileStorage& fs, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    cv::FileNode node = fs[n];
    if (!node.empty() && !node.isNone()) return node;
  }
  return cv::FileNode();
}

std::vector<double> toVector(const cv::Mat& m) {
  std::vector<double> v(m.total());
  for (size_t i = 0; i < m.total(); ++i) v[i] = m.at<double>(static_cast<int>(i));
  return v;
}

cv::Mat fromVector(const std::vector<double>& v) { return cv::Mat(v, true).reshape(1, 1); }

}  // namespace

std::string CameraCalibration::validate() const {
  if (image_size.width <= 0 || image_size.height <= 0) return "image size not set";
  if (!(K(0, 0) > 0 && K(1, 1) > 0)) return "camera_matrix has no positive focal length";
  if (distortion_model == "plumb_bob") {
    if (D.size() != 5 && D.size() != 4 && !D.empty()) return "plumb_bob needs 4 or 5 distortion coefficients";
  } else if (distortion_model == "rational_polynomial") {
    if (D.size() != 8) return "rational_polynomial needs 8 distortion coefficients";
  } else {
    return "unsupported distortion_model '" + distortion_model + "' (plumb_bob, rational_polynomial)";
  }
  if (!(P(0, 0) > 0 && P(1, 1) > 0)) return "projection_matrix has no positive focal length";
  return "";
}

std::string StereoRectifyParams::validate() const {
  if (!(alpha >= -1.0 && alpha <= 1.0)) return "alpha must be in [0, 1] (or -1 for OpenCV's default)";
  if (!(translation_scale > 0.0)) return "translation_scale must be > 0";
  return "";
}

bool readRosCameraYaml(const std::string& path, CameraCalibration* cam, std::string* error) {
  cv::FileStorage fs;
  if (!openStorage(path, &fs, error)) return false;
  const std::string where = " in " + path;
  if (fs["image_width"].empty() || fs["image_height"].empty()) {
    *error = "image_width / image_height missing" + where;
    return false;
  }
  *cam = CameraCalibration();
  cam->image_size = cv::Size(static_cast<int>(fs["image_width"]), static_cast<int>(fs["image_height"]));
  if (!fs["camera_name"].empty()) cam->camera_name = static_cast<std::string>(fs["camera_name"]);
  cv::Mat K;
  if (!readMatrixSized(fs["camera_matrix"], 3, 3, &K)) {
    *error = "camera_matrix missing or not 3x3" + where;
    return false;
  }
  cam->K = cv::Matx33d(K);
  if (!fs["distortion_model"].empty()) cam->distortion_model = static_cast<std::string>(fs["distortion_model"]);
  cv::Mat D;
  if (readMatrix(fs["distortion_coefficients"], &D)) cam->D = toVector(D);
  cv::Mat R, P;
  if (!fs["rectification_matrix"].empty()) {
    if (!readMatrixSized(fs["rectification_matrix"], 3, 3, &R)) {
      *error = "rectification_matrix is not 3x3" + where;
      return false;
    }
    cam->R = cv::Matx33d(R);
  }
  if (!fs["projection_matrix"].empty()) {
    if (!readMatrixSized(fs["projection_matrix"], 3, 4, &P)) {
      *error = "projection_matrix is not 3x4" + where;
      return false;
    }
    cam->P = cv::Matx34d(P);
  } else {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) cam->P(r, c) = cam->K(r, c);
  }
  const std::string v = cam->validate();
  if (!v.empty()) {
    *error = v + where;
    return false;
  }
  return true;
}

bool writeRosCameraYaml(const std::string& path, const CameraCalibration& cam, std::string* error) {
  std::ofstream out(path);
  if (!out) {
    *error = "cannot write " + path;
    return false;
  }
  auto mat = [&out](const char* name, int rows, int cols, const double* data) {
    out << name << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
    for (int i = 0; i < rows * cols; ++i) out << (i ? ", " : "") << data[i];
    out << "]\n";
  };
  out.precision(17);
  out << "image_width: " << cam.image_size.width << "\nimage_height: " << cam.image_size.height
      << "\ncamera_name: " << (cam.camera_name.empty() ? "camera" : cam.camera_name) << "\n";
  mat("camera_matrix", 3, 3, cam.K.val);
  out << "distortion_model: " << cam.distortion_model << "\n";
  mat("distortion_coefficients", 1, static_cast<int>(cam.D.size()), cam.D.data());
  mat("rectification_matrix", 3, 3, cam.R.val);
  mat("projection_matrix", 3, 4, cam.P.val);
  return static_cast<bool>(out);
}

bool rectifyStereo(const CameraCalibration& left_raw, const CameraCalibration& right_raw, const cv::Matx33d& R,
                   const cv::Vec3d& T_m, const StereoRectifyParams& params, StereoCalibration* stereo,
                   std::string* error) {
  const std::string pv = params.validate();
  if (!pv.empty()) {
    *error = pv;
    return false;
  }
  if (left_raw.image_size != right_raw.image_size) {
    *error = "left and right image sizes differ in the calibration";
    return false;
  }
  const double baseline = cv::norm(T_m);
  if (!(baseline > 0.0)) {
    *error = "stereo translation T is zero: no baseline";
    return false;
  }
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(cv::Mat(left_raw.K), fromVector(left_raw.D), cv::Mat(right_raw.K), fromVector(right_raw.D),
                    left_raw.image_size, cv::Mat(R), cv::Mat(T_m), R1, R2, P1, P2, Q,
                    params.zero_disparity ? cv::CALIB_ZERO_DISPARITY : 0, params.alpha, left_raw.image_size);
  stereo->left = left_raw;
  stereo->right = right_raw;
  stereo->left.R = cv::Matx33d(R1);
  stereo->right.R = cv::Matx33d(R2);
  stereo->left.P = cv::Matx34d(P1);
  stereo->right.P = cv::Matx34d(P2);
  stereo->R = R;
  stereo->T = T_m;
  stereo->baseline = baseline;
  if (!(P2.at<double>(0, 3) < 0.0)) {
    *error = "after rectification the right camera is not to the right of the left one (P2[0,3] >= 0): "
             "swap left and right, or check the sign of T";
    return false;
  }
  return true;
}

bool readOpenCvStereoCalibration(const std::string& path, const StereoRectifyParams& params,
                                 StereoCalibration* stereo, std::string* error) {
  cv::FileStorage fs;
  if (!openStorage(path, &fs, error)) return false;
  const std::string where = " in " + path;
  CameraCalibration left, right;
  cv::Mat K1, K2, D1, D2, R, T;
  if (!readMatrixSized(firstOf(fs, {"K1", "M1", "cameraMatrix1", "camera_matrix_1"}), 3, 3, &K1) ||
      !readMatrixSized(firstOf(fs, {"K2", "M2", "cameraMatrix2", "camera_matrix_2"}), 3, 3, &K2)) {
    *error = "K1 / K2 (3x3) missing" + where;
    return false;
  }
  if (!readMatrix(firstOf(fs, {"D1", "distCoeffs1", "dist_coeffs_1"}), &D1) ||
      !readMatrix(firstOf(fs, {"D2", "distCoeffs2", "dist_coeffs_2"}), &D2)) {
    *error = "D1 / D2 missing" + where;
    return false;
  }
  cv::Mat Rv;
  if (!readMatrix(fs["R"], &Rv)) {
    *error = "R missing" + where;
    return false;
  }
  if (Rv.total() == 3) {
    cv::Rodrigues(Rv.reshape(1, 3), R);
  } else if (Rv.total() == 9) {
    R = Rv.reshape(1, 3);
  } else {
    *error = "R must be 3x3 or a Rodrigues 3-vector" + where;
    return false;
  }
  if (!readMatrixSized(fs["T"], 3, 1, &T)) {
    *error = "T (3 values) missing" + where;
    return false;
  }
  cv::Size size;
  if (!fs["image_width"].empty() && !fs["image_height"].empty()) {
    size = cv::Size(static_cast<int>(fs["image_width"]), static_cast<int>(fs["image_height"]));
  } else {
    cv::Mat s;
    if (readMatrix(firstOf(fs, {"imageSize", "image_size", "size"}), &s) && s.total() == 2)
      size = cv::Size(static_cast<int>(s.at<double>(0)), static_cast<int>(s.at<double>(1)));
  }
  if (size.width <= 0 || size.height <= 0) {
    *error = "image size missing (image_width + image_height, or imageSize: [w, h])" + where;
    return false;
  }
  left.image_size = right.image_size = size;
  left.K = cv::Matx33d(K1);
  right.K = cv::Matx33d(K2);
  left.D = toVector(D1);
  right.D = toVector(D2);
  left.distortion_model = left.D.size() == 8 ? "rational_polynomial" : "plumb_bob";
  right.distortion_model = right.D.size() == 8 ? "rational_polynomial" : "plumb_bob";
  left.camera_name = "left";
  right.camera_name = "right";
  const cv::Vec3d T_m(T.at<double>(0) * params.translation_scale, T.at<double>(1) * params.translation_scale,
                      T.at<double>(2) * params.translation_scale);
  if (!rectifyStereo(left, right, cv::Matx33d(R), T_m, params, stereo, error)) {
    *error += where;
    return false;
  }
  for (const CameraCalibration* c : {&stereo->left, &stereo->right}) {
    const std::string v = c->validate();
    if (!v.empty()) {
      *error = c->camera_name + ": " + v + where;
      return false;
    }
  }
  return true;
}

cv::Vec3d MulticamCamera::centre() const { return -(R_cw.t() * t_cw); }

bool readMulticamConfig(const std::string& path, double translation_scale, MulticamCamera* camera,
                        std::string* error) {
  cv::FileStorage fs;
  if (!openStorage(path, &fs, error)) return false;
  const std::string where = " in " + path;
  cv::Mat K, D, r, t;
  if (!readMatrixSized(firstOf(fs, {"CameraMatrix", "camera_matrix", "K"}), 3, 3, &K)) {
    *error = "CameraMatrix (3x3) missing" + where;
    return false;
  }
  if (!readMatrix(firstOf(fs, {"DistortionCoeffs", "distortion_coefficients", "D"}), &D)) {
    *error = "DistortionCoeffs missing" + where;
    return false;
  }
  if (!readMatrix(firstOf(fs, {"Rotation", "rvec", "R"}), &r) || (r.total() != 3 && r.total() != 9)) {
    *error = "Rotation (Rodrigues 3x1 or 3x3) missing" + where;
    return false;
  }
  if (!readMatrixSized(firstOf(fs, {"Translation", "tvec", "T"}), 3, 1, &t)) {
    *error = "Translation (3x1) missing" + where;
    return false;
  }
  *camera = MulticamCamera();
  camera->intrinsics.K = cv::Matx33d(K);
  camera->intrinsics.D = toVector(D);
  camera->intrinsics.distortion_model = camera->intrinsics.D.size() == 8 ? "rational_polynomial" : "plumb_bob";
  for (int rr = 0; rr < 3; ++rr)
    for (int c = 0; c < 3; ++c) camera->intrinsics.P(rr, c) = camera->intrinsics.K(rr, c);
  cv::Mat Rm;
  if (r.total() == 3)
    cv::Rodrigues(r.reshape(1, 3), Rm);
  else
    Rm = r.reshape(1, 3);
  camera->R_cw = cv::Matx33d(Rm);
  camera->t_cw = cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)) * translation_scale;
  if (std::abs(cv::determinant(Rm) - 1.0) > 1e-6) {
    *error = "Rotation is not a rotation (det != 1)" + where;
    return false;
  }
  if (!(camera->intrinsics.K(0, 0) > 0 && camera->intrinsics.K(1, 1) > 0)) {
    *error = "CameraMatrix has no positive focal length" + where;
    return false;
  }
  return true;
}

}  // namespace video
}  // namespace fiv
