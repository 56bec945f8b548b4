// A pose from tf as an Eigen isometry, the one lookup the fluid and compositor nodelets share.
#pragma once

#include <Eigen/Geometry>
#include <ros/time.h>
#include <tf2_ros/buffer.h>

#include <string>

namespace fiv {

// target <- source: the identity for the same frame, else tf at `stamp`, else its latest
// transform. Waits up to wait_s wall seconds for the latest (sim time may stand still while the
// lockstep player waits for this frame). False with the reason.
bool lookupPose(const tf2_ros::Buffer& tf, const std::string& target, const std::string& source, const ros::Time& stamp,
                double wait_s, Eigen::Isometry3d* target_from_source, std::string* why);

}  // namespace fiv
