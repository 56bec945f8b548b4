// The camera of one exported frame as JSON, for the Blender and Houdini importers: the
// intrinsics of the image the fluid is composited into, its size, and its pose in the world.
//   {"frame": 12, "stamp": 1001.8, "image_size": [320, 240], "K": [[fx,0,cx],[0,fy,cy],[0,0,1]],
//    "world_from_camera": [[r00,r01,r02,tx],...,[0,0,0,1]], "position": [tx,ty,tz],
//    "quaternion_xyzw": [...], "world_frame": "fiv_world", "camera_frame": "stereo_left_optical",
//    "camera_axes": "x right, y down, z forward (optical)", "units": "metres"}
#pragma once

#include <Eigen/Geometry>

#include <string>

namespace fiv {
namespace exporting {

struct CameraExport {
  int frame = 0;                 // exported frame index
  double stamp = 0.0;            // s
  int width = 0, height = 0;     // pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // pixels (rectified: P's left 3x3)
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();  // optical frame, metres
  std::string world_frame = "fiv_world";
  std::string camera_frame = "stereo_left_optical";
  std::string validate() const;  // empty when usable
};

// The JSON text (one object, numbers with full double precision).
std::string cameraToJson(const CameraExport& camera);
// Writes cameraToJson to `path`; false with the reason on a bad camera or a write error.
bool writeCameraJson(const std::string& path, const CameraExport& camera, std::string* error = nullptr);
// Reads what writeCameraJson writes (cv::FileStorage's JSON parser); false with the reason.
bool readCameraJson(const std::string& path, CameraExport* camera, std::string* error = nullptr);

}  // namespace exporting
}  // namespace fiv
