// Multi-camera visual hull (paper §2 / §7 "other inputs"): N calibrated cameras with
// foreground silhouettes -> voxel carving on a regular grid -> closed mesh (marching tetrahedra
// of the smoothed occupancy, so always closed, two-manifold and outward). ROS-free.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace completion {

// A general pinhole camera with OpenCV distortion: x_cam = R * X_world + t (metres).
struct CalibratedCamera {
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Mat distortion;                 // 1x4/5/8 (OpenCV order) or empty
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t = cv::Vec3d(0, 0, 0);   // metres
  int width = 0, height = 0;
  Eigen::Vector3d centre() const;     // camera centre in the world
};

// Reads an OpenCV FileStorage with CameraMatrix, DistortionCoeffs, Rotation (Rodrigues) and
// Translation (in `translation_scale` units per metre, e.g. 1000 for mm). False + reason on error.
bool readCameraConfig(const std::string& path, double translation_scale, int width, int height,
                      CalibratedCamera* camera, std::string* error);

struct VisualHullParams {
  Eigen::Vector3f min_corner = Eigen::Vector3f(-2.f, -2.f, -0.2f);  // m, world bounds to carve
  Eigen::Vector3f max_corner = Eigen::Vector3f(2.f, 2.f, 2.2f);     // m
  float voxel_size = 0.03f;     // m
  int min_views = 0;            // a voxel must be inside the image of at least this many cameras (0 = all)
  int max_misses = 0;           // a voxel survives background in this many cameras (approximate calibrations)
  int smoothing_passes = 1;     // 3x3x3 box-filter passes on the occupancy before extraction
  bool keep_largest = false;    // keep only the largest connected component of the mesh
  std::string validate() const;
};

struct VisualHullResult {
  VoxelGrid occupancy;          // 1 inside every silhouette, 0 outside (smoothed), quantity "occupancy"
  Mesh mesh;                    // closed, outward, normals
  long occupied_voxels = 0;
  std::string error;
};

// silhouettes[i]: CV_8UC1 (!= 0 foreground) of cameras[i], the camera's raw (distorted) image.
// A voxel is occupied when it projects onto foreground in every camera whose image it falls in
// (all but max_misses of them), and falls in at least min_views images. Bad input (size mismatch, empty or all-background
// silhouette) returns an error and an empty mesh.
VisualHullResult visualHull(const std::vector<CalibratedCamera>& cameras, const std::vector<cv::Mat>& silhouettes,
                            const VisualHullParams& params);

}  // namespace completion
}  // namespace fiv
