// Anchors of a fluid scene measured in the footage, in the gravity-aligned world frame (z up):
// the floor plane, the object's box over the frames seen and the path it is heading along, the
// background's extent. anchored_scene.h places pools, emitters and the domain relative to them.
//
//   AnchorTracker tracker;
//   tracker.setBackground(background_mesh_camera, world_from_camera);  // once: floor, extent
//   tracker.addObject(object_mesh_world, stamp);                       // per object frame
//   SceneAnchors a = tracker.anchors();
//
// Only std and Eigen here (the floor fit uses floor_plane.h, PCL, in the .cpp).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/fluid/floor_plane.h"

#include <Eigen/Geometry>

#include <string>

namespace fiv {
namespace fluid {

struct SceneAnchors {
  // The floor: up . p + floor_offset = 0 (world frame, up within max_angle_deg of +z).
  bool have_floor = false;
  Eigen::Vector3d floor_up = Eigen::Vector3d::UnitZ();
  double floor_offset = 0.0;
  double floorHeightAt(double x, double y) const;  // z of the floor below (x, y); 0 without a floor

  // The object (every object frame seen so far).
  bool have_object = false;
  int object_frames = 0;
  Eigen::AlignedBox3d object_box;      // union of the frames' boxes (m)
  Eigen::AlignedBox3d object_last;     // the last frame's box
  Eigen::Vector3d object_velocity = Eigen::Vector3d::Zero();  // m/s, horizontal (z = 0)
  // object_box and object_last moved on by object_velocity for path_horizon s, clipped to the
  // background's horizontal extent when known: where the object is expected to go.
  Eigen::AlignedBox3d object_path;
  // Its largest part (the connected component with the largest box): the object anchors are
  // taken on it, so that with several objects (a crate and a ball) a pour lands on one of them.
  Eigen::AlignedBox3d main_box;        // over the frames seen
  Eigen::AlignedBox3d main_last;       // in the newest frame
  Eigen::Vector2d main_top_xy = Eigen::Vector2d::Zero();       // x, y where it is highest (its vertices
  Eigen::Vector2d main_last_top_xy = Eigen::Vector2d::Zero();  // within 5 cm of its top), highest frame / newest
  // The anchor points (newest: of the newest frame, else over the frames seen): top = where the
  // largest part is highest, at its top z; centre = its box centre; bottom = below the centre, at its lowest z.
  Eigen::Vector3d objectTop(bool newest = false) const;
  Eigen::Vector3d objectCentre(bool newest = false) const;
  Eigen::Vector3d objectBottom(bool newest = false) const;

  // The background's extent (vertex quantiles, see AnchorParams).
  bool have_background = false;
  Eigen::AlignedBox3d background_box;

  std::string describe() const;  // one line for the log
};

struct AnchorParams {
  double path_horizon = 2.0;          // s the object's motion is extrapolated past the last frame seen
  int min_object_frames = 3;          // object frames seen before a scene that needs the object is placed
                                      // (the first has no measured velocity: its heading needs two boxes)
  double background_quantile = 0.02;  // fraction of the background vertices left out at each end of each axis
  double max_floor_angle_deg = 15.0;  // deg: a floor's normal is at most this far from the world's up
  FloorPlaneParams floor;             // RANSAC settings (down_hint and max_angle_deg are set from the above)
  std::string validate() const;       // empty when usable, else the reason
};

class AnchorTracker {
 public:
  explicit AnchorTracker(const AnchorParams& params = AnchorParams());

  // The static scene, in its own (camera) frame with the camera at the origin, and its pose in
  // the world. Sets the extent, and the floor when a plane within max_floor_angle_deg of the
  // world's up holds enough of it. Empty when a floor was found, else why not (the extent is
  // still set when the mesh has vertices).
  std::string setBackground(const Mesh& mesh, const Eigen::Isometry3d& world_from_mesh);
  // One object frame in the world frame at `stamp` (s). An empty mesh is ignored.
  void addObject(const Mesh& world_mesh, double stamp);
  SceneAnchors anchors() const;
  void reset();  // forgets the object frames (the background is kept)

 private:
  void updatePath();
  AnchorParams params_;
  SceneAnchors a_;
  Eigen::Vector3d first_centre_ = Eigen::Vector3d::Zero();
  double first_stamp_ = 0.0, last_stamp_ = 0.0;
  Eigen::Vector3d last_vertex_velocity_ = Eigen::Vector3d::Zero();
};

}  // namespace fluid
}  // namespace fiv
