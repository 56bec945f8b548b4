#include "fiv_ros/emitter_messages.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace fiv {

geometry_msgs::Pose emitterPose(const Eigen::Vector3d& position, const Eigen::Vector3d& direction) {
  geometry_msgs::Pose pose;
  pose.position.x = position.x();
  pose.position.y = position.y();
  pose.position.z = position.z();
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), direction.normalized());
  pose.orientation.x = q.x();
  pose.orientation.y = q.y();
  pose.orientation.z = q.z();
  pose.orientation.w = q.w();
  return pose;
}

bool poseToEmitter(const geometry_msgs::Pose& pose, Eigen::Vector3d* position, Eigen::Vector3d* direction) {
  *position = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  const Eigen::Quaterniond q(pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z);
  if (!position->allFinite() || !q.coeffs().allFinite() || !(q.norm() > 1e-9)) return false;
  *direction = q.normalized() * Eigen::Vector3d::UnitX();
  return true;
}

visualization_msgs::Marker emitterMarker(int id, const std::string& frame, const ros::Time& stamp,
                                         const Eigen::Vector3d& position, const Eigen::Vector3d& direction,
                                         double radius, double speed, bool enabled) {
  visualization_msgs::Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = "fiv_emitters";
  m.id = id;
  m.type = visualization_msgs::Marker::ARROW;
  m.action = enabled ? visualization_msgs::Marker::ADD : visualization_msgs::Marker::DELETE;
  m.pose = emitterPose(position, direction);
  m.scale.x = std::max(0.05, 0.2 * speed);
  m.scale.y = m.scale.z = std::max(0.01, radius);
  m.color.r = 0.1f;
  m.color.g = 0.5f;
  m.color.b = 1.0f;
  m.color.a = 0.8f;
  return m;
}

visualization_msgs::InteractiveMarker emitterInteractiveMarker(const std::string& name, const std::string& frame,
                                                               double scale, const Eigen::Vector3d& position,
                                                               const Eigen::Vector3d& direction, double radius,
                                                               bool enabled) {
  visualization_msgs::InteractiveMarker im;
  im.header.frame_id = frame;
  im.name = name;
  im.description = name + (enabled ? "" : " (off)");
  im.scale = float(scale);
  im.pose = emitterPose(position, direction);

  // The emitter itself: an arrow along its direction and its disc, green (on) or grey (off).
  visualization_msgs::InteractiveMarkerControl body;
  body.name = "body";
  body.always_visible = true;
  body.interaction_mode = visualization_msgs::InteractiveMarkerControl::MENU;
  visualization_msgs::Marker arrow;
  arrow.type = visualization_msgs::Marker::ARROW;
  arrow.scale.x = std::max(0.1, 0.6 * scale);
  arrow.scale.y = arrow.scale.z = std::max(0.02, 0.5 * radius);
  arrow.pose.orientation.w = 1.0;
  visualization_msgs::Marker disc;
  disc.type = visualization_msgs::Marker::CYLINDER;  // axis z -> turned onto x
  disc.scale.x = disc.scale.y = 2 * radius;
  disc.scale.z = 0.01;
  disc.pose.orientation.y = std::sqrt(0.5);
  disc.pose.orientation.w = std::sqrt(0.5);
  for (visualization_msgs::Marker* m : {&arrow, &disc}) {
    m->color.r = enabled ? 0.1f : 0.5f;
    m->color.g = enabled ? 0.8f : 0.5f;
    m->color.b = enabled ? 0.3f : 0.5f;
    m->color.a = enabled ? 1.0f : 0.5f;
  }
  body.markers = {arrow, disc};
  im.controls.push_back(body);

  // 6-DOF: move along and rotate about each axis of the marker's frame.
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    visualization_msgs::InteractiveMarkerControl c;
    // A control acts along / about its own x-axis: identity, or x turned onto z (y) or y (z).
    c.orientation.w = std::sqrt(0.5);
    c.orientation.x = a == 0 ? std::sqrt(0.5) : 0.0;
    c.orientation.y = a == 2 ? std::sqrt(0.5) : 0.0;
    c.orientation.z = a == 1 ? std::sqrt(0.5) : 0.0;
    c.name = std::string("move_") + axes[a];
    c.interaction_mode = visualization_msgs::InteractiveMarkerControl::MOVE_AXIS;
    im.controls.push_back(c);
    c.name = std::string("rotate_") + axes[a];
    c.interaction_mode = visualization_msgs::InteractiveMarkerControl::ROTATE_AXIS;
    im.controls.push_back(c);
  }
  return im;
}

}  // namespace fiv
