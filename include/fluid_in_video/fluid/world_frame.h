// Where the gravity-aligned world frame (fiv_world, z up) comes from: the input's own transform
// when it carries one, else the background's floor plane (floor_plane.h), else nowhere, in which
// case the fluid cannot run. One decision, one log line, for every front end (the floor-plane
// nodelet, the offline pipeline).
//
//   WorldFrameDecision d = decideWorldFrame(input_has_world ? &T : nullptr, &background_mesh, params);
//   log(d.error ? ERROR : INFO, d.line);
//
// Only std and Eigen here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/fluid/floor_plane.h"

#include <Eigen/Geometry>

#include <string>

namespace fiv {
namespace fluid {

struct WorldFrameParams {
  bool estimate = true;                   // no world frame in the input: estimate it from the floor
  FloorPlaneParams floor;                 // the floor fit (down_hint: roughly down in the camera frame)
  std::string world_frame = "fiv_world";  // names for the line
  std::string camera_frame = "stereo_left_optical";
  // How the user can give the frame, for the line when there is none (front-end specific).
  std::string how_to_give = "a fiv_world -> stereo_left_optical transform in the input's /tf_static";
};

struct WorldFrameDecision {
  enum class Source { kInput, kFloor, kNone };
  Source source = Source::kNone;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  FloorPlaneResult floor;      // the fit, when one was tried
  bool error = false;          // kNone: the line is an error
  std::string line;            // one line for the log: the plane found, or what is missing and how to give it
};

// from_input: the input's world <- camera transform, or null when it has none. background: the
// static scene in the camera frame (camera at the origin), or null / empty when there is none yet.
// With both, the input's transform is kept and the line says how far the floor's up is from it.
WorldFrameDecision decideWorldFrame(const Eigen::Isometry3d* from_input, const Mesh* background,
                                    const WorldFrameParams& params);

// Pitch (the optical axis below the horizon, positive down) and roll (the camera's x axis above
// the horizon, positive when its right side is up) in a z-up world, deg, for log lines.
void cameraPitchRoll(const Eigen::Isometry3d& world_from_camera, double* pitch_deg, double* roll_deg);

}  // namespace fluid
}  // namespace fiv
