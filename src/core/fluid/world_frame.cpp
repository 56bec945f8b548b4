#include "fluid_in_video/fluid/world_frame.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fiv {
namespace fluid {

namespace {
constexpr double kDeg = 180.0 / M_PI;
}

void cameraPitchRoll(const Eigen::Isometry3d& world_from_camera, double* pitch_deg, double* roll_deg) {
  const Eigen::Matrix3d& R = world_from_camera.linear();
  // Optical axis (camera z) below the horizon; camera x above it.
  *pitch_deg = std::asin(std::clamp(-R(2, 2), -1.0, 1.0)) * kDeg;
  *roll_deg = std::asin(std::clamp(R(2, 0), -1.0, 1.0)) * kDeg;
}

WorldFrameDecision decideWorldFrame(const Eigen::Isometry3d* from_input, const Mesh* background,
                                    const WorldFrameParams& params) {
  WorldFrameDecision d;
  const bool have_background = background && !background->empty();
  if (have_background && (params.estimate || from_input)) d.floor = estimateFloorPlane(*background, params.floor);
  char buf[600];
  if (from_input) {
    d.source = WorldFrameDecision::Source::kInput;
    d.world_from_camera = *from_input;
    const Eigen::Vector3d up_input = from_input->linear().transpose() * Eigen::Vector3d::UnitZ();
    if (d.floor.ok) {
      const double ang = std::acos(std::clamp(up_input.normalized().dot(d.floor.up), -1.0, 1.0)) * kDeg;
      std::snprintf(buf, sizeof(buf), "%s -> %s from the input (kept); the background's floor plane is %.2f deg from it",
                    params.world_frame.c_str(), params.camera_frame.c_str(), ang);
    } else {
      std::snprintf(buf, sizeof(buf), "%s -> %s from the input", params.world_frame.c_str(), params.camera_frame.c_str());
    }
    d.line = buf;
    return d;
  }
  if (params.estimate && d.floor.ok) {
    d.source = WorldFrameDecision::Source::kFloor;
    d.world_from_camera = d.floor.world_from_input;
    double pitch = 0, roll = 0;
    cameraPitchRoll(d.world_from_camera, &pitch, &roll);
    const double support = d.floor.points > 0 ? 100.0 * d.floor.inliers / d.floor.points : 0.0;
    std::snprintf(buf, sizeof(buf),
                  "no %s in the input: estimated from the background's floor plane: up (%.3f, %.3f, %.3f) in %s, camera "
                  "%.2f m above the floor, pitched %.1f deg down, rolled %.1f deg, %.0f %% of the background on it",
                  params.world_frame.c_str(), d.floor.up.x(), d.floor.up.y(), d.floor.up.z(), params.camera_frame.c_str(),
                  d.floor.camera_height, pitch, roll, support);
    d.line = buf;
    return d;
  }
  d.source = WorldFrameDecision::Source::kNone;
  d.error = true;
  std::string why;
  if (!params.estimate) why = "estimating it from the floor is off";
  else if (!have_background) why = "there is no background geometry to find a floor in";
  else why = "no floor plane in the background (" + d.floor.error + ")";
  d.line = "no " + params.world_frame + " -> " + params.camera_frame + " in the input and " + why +
           ": no gravity, so no fluid; every frame goes to the video without it. Give the frame with " +
           params.how_to_give;
  return d;
}

}  // namespace fluid
}  // namespace fiv
