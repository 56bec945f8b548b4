// camera_info pairs to the core's StereoCamera, through image_geometry::StereoCameraModel.
#pragma once

#include "fluid_in_video/common/stereo_camera.h"

#include <image_geometry/stereo_camera_model.h>
#include <sensor_msgs/CameraInfo.h>

#include <string>

namespace fiv {

// Fills *camera from a rectified left/right camera_info pair. False, with the reason in
// *error, when the pair is unusable: uncalibrated (K all zero), different image sizes, or a
// right P[3] that gives no positive baseline.
bool cameraInfoToStereoCamera(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                              StereoCamera* camera, std::string* error = nullptr);

// Same, from an already-built model.
bool stereoModelToStereoCamera(const image_geometry::StereoCameraModel& model, StereoCamera* camera,
                               std::string* error = nullptr);

// The intrinsics of one rectified camera (P, else K; baseline 1, unused). False when fx or fy is
// not positive.
bool cameraInfoToLeftCamera(const sensor_msgs::CameraInfo& info, StereoCamera* camera);

// camera_info of a rectified pair for a StereoCamera (plumb_bob, zero distortion, right
// P[3] = -fx*B), the inverse of cameraInfoToStereoCamera; used by the generator and tools.
void stereoCameraToCameraInfo(const StereoCamera& camera, sensor_msgs::CameraInfo* left, sensor_msgs::CameraInfo* right);

}  // namespace fiv
