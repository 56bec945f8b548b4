// A fluid emitter's pose as a marker's (fluid/emitters, the authoring markers): the position, and
// an orientation whose x-axis is the emitter's direction.
#pragma once

#include <Eigen/Core>
#include <geometry_msgs/Pose.h>
#include <ros/time.h>
#include <visualization_msgs/InteractiveMarker.h>
#include <visualization_msgs/Marker.h>

#include <string>

namespace fiv {

// The orientation turned minimally from x onto the direction.
geometry_msgs::Pose emitterPose(const Eigen::Vector3d& position, const Eigen::Vector3d& direction);
// Back: the position and the x-axis of the (normalised) orientation; false when either is not
// finite or the quaternion is zero.
bool poseToEmitter(const geometry_msgs::Pose& pose, Eigen::Vector3d* position, Eigen::Vector3d* direction);

// Emitter `id` on fluid/emitters: ns "fiv_emitters", an ARROW at its pose (length ~ the distance
// travelled in 0.2 s, width the radius), ADD when enabled, DELETE when not.
visualization_msgs::Marker emitterMarker(int id, const std::string& frame, const ros::Time& stamp,
                                         const Eigen::Vector3d& position, const Eigen::Vector3d& direction,
                                         double radius, double speed, bool enabled);

// The rviz handle of an emitter: its arrow and disc (green when on, grey when off; a MENU
// control) and 6-DOF move / rotate controls along the marker's own axes; `scale` in m.
visualization_msgs::InteractiveMarker emitterInteractiveMarker(const std::string& name, const std::string& frame,
                                                               double scale, const Eigen::Vector3d& position,
                                                               const Eigen::Vector3d& direction, double radius,
                                                               bool enabled);

}  // namespace fiv
