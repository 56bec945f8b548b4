#include "fiv_ros/camera_conversions.h"

#include <sstream>

namespace fiv {

bool stereoModelToStereoCamera(const image_geometry::StereoCameraModel& model, StereoCamera* camera,
                               std::string* error) {
  StereoCamera c;
  const image_geometry::PinholeCameraModel& l = model.left();
  const image_geometry::PinholeCameraModel& r = model.right();
  c.fx = l.fx();
  c.fy = l.fy();
  c.cx = l.cx();
  c.cy = l.cy();
  c.cx_right = r.cx();
  c.baseline = model.baseline();
  c.width = static_cast<int>(l.fullResolution().width);
  c.height = static_cast<int>(l.fullResolution().height);
  const std::string problem = c.validate();
  if (!problem.empty()) { if (error) *error = problem; return false; }
  *camera = c;
  return true;
}

bool cameraInfoToStereoCamera(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                              StereoCamera* camera, std::string* error) {
  std::ostringstream err;
  if (left.K[0] == 0.0 || right.K[0] == 0.0) err << "camera_info is uncalibrated (K[0] = 0)";
  else if (left.width != right.width || left.height != right.height)
    err << "left is " << left.width << "x" << left.height << " but right is " << right.width << "x" << right.height;
  else if (left.P[0] == 0.0 || right.P[0] == 0.0) err << "camera_info has no projection matrix P";
  if (!err.str().empty()) { if (error) *error = err.str(); return false; }
  // image_geometry asserts (aborting the process) when the two frame_ids differ, yet drivers
  // commonly stamp the right info with its own optical frame: the geometry we need is all in
  // K/P, so compare on a copy that carries the left frame.
  sensor_msgs::CameraInfo right_same_frame = right;
  right_same_frame.header.frame_id = left.header.frame_id;
  image_geometry::StereoCameraModel model;
  if (!model.fromCameraInfo(left, right_same_frame)) { if (error) *error = "image_geometry rejected the camera_info pair"; return false; }
  return stereoModelToStereoCamera(model, camera, error);
}

bool cameraInfoToLeftCamera(const sensor_msgs::CameraInfo& info, StereoCamera* camera) {
  StereoCamera c;
  const bool px = info.P[0] != 0.0, py = info.P[5] != 0.0;
  c.fx = px ? info.P[0] : info.K[0];
  c.cx = px ? info.P[2] : info.K[2];
  c.fy = py ? info.P[5] : info.K[4];
  c.cy = py ? info.P[6] : info.K[5];
  c.cx_right = c.cx;
  c.baseline = 1.0;
  c.width = static_cast<int>(info.width);
  c.height = static_cast<int>(info.height);
  *camera = c;
  return c.fx > 0 && c.fy > 0;
}

void stereoCameraToCameraInfo(const StereoCamera& camera, sensor_msgs::CameraInfo* left, sensor_msgs::CameraInfo* right) {
  for (int side = 0; side < 2; ++side) {
    sensor_msgs::CameraInfo& info = side == 0 ? *left : *right;
    const double cx = side == 0 ? camera.cx : camera.cx_right;
    info.width = static_cast<std::uint32_t>(camera.width);
    info.height = static_cast<std::uint32_t>(camera.height);
    info.distortion_model = "plumb_bob";
    info.D.assign(5, 0.0);
    info.K = {camera.fx, 0, cx, 0, camera.fy, camera.cy, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {camera.fx, 0, cx, side == 0 ? 0.0 : -camera.fx * camera.baseline, 0, camera.fy, camera.cy, 0, 0, 0, 1, 0};
  }
}

}  // namespace fiv
