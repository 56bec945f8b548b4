#include "fluid_in_video/export/camera_json.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace fiv {
namespace exporting {

namespace {

void setError(std::string* error, const std::string& what) {
  if (error) *error = what;
}

template <typename M>
void writeRows(std::ostream& o, const M& m) {
  o << '[';
  for (int r = 0; r < m.rows(); ++r) {
    o << (r ? ", [" : "[");
    for (int c = 0; c < m.cols(); ++c) o << (c ? ", " : "") << m(r, c);
    o << ']';
  }
  o << ']';
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

std::string CameraExport::validate() const {
  if (width <= 0 || height <= 0) return "image size must be positive";
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) return "K needs positive focal lengths";
  if (!K.allFinite() || !world_from_camera.matrix().allFinite()) return "K or the pose is not finite";
  const Eigen::Matrix3d R = world_from_camera.linear();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6) return "the pose's rotation is not orthonormal";
  return "";
}

std::string cameraToJson(const CameraExport& c) {
  std::ostringstream o;
  o << std::setprecision(17);
  const Eigen::Quaterniond q(c.world_from_camera.linear());
  const Eigen::Vector3d t = c.world_from_camera.translation();
  o << "{\n  \"frame\": " << c.frame << ",\n  \"stamp\": " << c.stamp << ",\n  \"image_size\": [" << c.width << ", "
    << c.height << "],\n  \"K\": ";
  writeRows(o, c.K);
  o << ",\n  \"world_from_camera\": ";
  writeRows(o, c.world_from_camera.matrix());
  o << ",\n  \"position\": [" << t.x() << ", " << t.y() << ", " << t.z() << "],\n  \"quaternion_xyzw\": [" << q.x()
    << ", " << q.y() << ", " << q.z() << ", " << q.w() << "],\n  \"world_frame\": " << quoted(c.world_frame)
    << ",\n  \"camera_frame\": " << quoted(c.camera_frame)
    << ",\n  \"camera_axes\": \"x right, y down, z forward (optical)\",\n  \"units\": \"metres\"\n}\n";
  return o.str();
}

bool writeCameraJson(const std::string& path, const CameraExport& camera, std::string* error) {
  const std::string bad = camera.validate();
  if (!bad.empty()) {
    setError(error, "camera: " + bad);
    return false;
  }
  std::ofstream f(path);
  if (!(f << cameraToJson(camera)) || !f.flush()) {
    setError(error, "cannot write " + path);
    return false;
  }
  return true;
}

bool readCameraJson(const std::string& path, CameraExport* camera, std::string* error) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened()) {
      setError(error, "cannot open " + path);
      return false;
    }
    CameraExport c;
    c.frame = static_cast<int>(fs["frame"]);
    c.stamp = static_cast<double>(fs["stamp"]);
    const cv::FileNode size = fs["image_size"], K = fs["K"], T = fs["world_from_camera"];
    if (size.size() != 2 || K.size() != 3 || T.size() != 4) {
      setError(error, path + ": image_size, K or world_from_camera missing or malformed");
      return false;
    }
    c.width = static_cast<int>(size[0]);
    c.height = static_cast<int>(size[1]);
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c.K(r, k) = static_cast<double>(K[r][k]);
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) m(r, k) = static_cast<double>(T[r][k]);
    c.world_from_camera.matrix() = m;
    c.world_frame = static_cast<std::string>(fs["world_frame"]);
    c.camera_frame = static_cast<std::string>(fs["camera_frame"]);
    const std::string bad = c.validate();
    if (!bad.empty()) {
      setError(error, path + ": " + bad);
      return false;
    }
    *camera = c;
    return true;
  } catch (const cv::Exception& e) {
    setError(error, path + ": " + e.what());
    return false;
  }
}

}  // namespace exporting
}  // namespace fiv
