// Gravity from the background's dominant floor plane: RANSAC plane fits (PCL) on points of the
// static background (the stereo stage's /fiv/background/mesh, or disparity points), the plane
// chosen by its normal being close to a configured "roughly down" and by its support; it
// defines the gravity-aligned frame fiv_world (z up, origin on the floor below the camera).
// Only std and Eigen in this header (PCL in floor_plane.cpp).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace fiv {
namespace fluid {

struct FloorPlaneParams {
  Eigen::Vector3d down_hint{0.0, 1.0, 0.0};  // roughly down in the input frame (stereo_left_optical: +y)
  double max_angle_deg = 40.0;     // deg: planes whose normal is further from the hint are not floors
  double distance_threshold = 0.02;  // m: RANSAC inlier distance
  int max_iterations = 2000;       // RANSAC iterations per plane
  int max_planes = 5;              // planes extracted one after another (floor, wall, box top ...)
  double min_support = 0.05;       // fraction of the points a floor must hold
  int mesh_samples = 30000;        // points sampled (area-uniform, deterministic) on a mesh
  bool camera_facing_only = true;  // mesh: sample only triangles facing the frame origin (the camera)
  unsigned seed = 1;               // RANSAC and sampling
  std::string validate() const;    // empty when usable, else the reason
};

struct FloorPlaneResult {
  bool ok = false;
  std::string error;               // why not, when !ok
  Eigen::Vector3d up = Eigen::Vector3d::Zero();  // unit floor normal (against the hint), input frame
  double offset = 0.0;             // plane: up . p + offset = 0 (m)
  double camera_height = 0.0;      // m: distance of the input frame's origin above the plane
  double angle_to_hint_deg = 0.0;
  int inliers = 0;
  int points = 0;
  int planes_tried = 0;
  // fiv_world <- input frame: p_world = world_from_input * p_input. z = up, origin = the foot of
  // the input origin on the plane, x = the input x axis projected on the plane.
  Eigen::Isometry3d world_from_input = Eigen::Isometry3d::Identity();
};

FloorPlaneResult estimateFloorPlane(const std::vector<Eigen::Vector3f>& points, const FloorPlaneParams& params);
// Area-uniform samples of the mesh's triangles (optionally only those facing the origin), then
// estimateFloorPlane.
FloorPlaneResult estimateFloorPlane(const Mesh& mesh, const FloorPlaneParams& params);
// Frame of a plane (see world_from_input).
Eigen::Isometry3d worldFromFloor(const Eigen::Vector3d& up, double offset);

}  // namespace fluid
}  // namespace fiv
