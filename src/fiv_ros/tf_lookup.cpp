#include "fiv_ros/tf_lookup.h"

#include <ros/rate.h>
#include <ros/wall_timer.h>
#include <tf2_eigen/tf2_eigen.h>

namespace fiv {

bool lookupPose(const tf2_ros::Buffer& tf, const std::string& target, const std::string& source, const ros::Time& stamp,
                double wait_s, Eigen::Isometry3d* T, std::string* why) {
  if (source.empty()) return (*why = "empty header.frame_id", false);
  if (source == target) return (T->setIdentity(), true);
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(wait_s);
  while (!tf.canTransform(target, source, ros::Time(0)) && ros::WallTime::now() < until)
    ros::WallDuration(0.01).sleep();
  for (const ros::Time t : {stamp, ros::Time(0)}) {
    try {
      *T = tf2::transformToEigen(tf.lookupTransform(target, source, t));
      return true;
    } catch (const tf2::TransformException& e) {
      *why = "no transform " + target + " <- " + source + ": " + e.what();
    }
    if (t.isZero()) break;
  }
  return false;
}

}  // namespace fiv
