#include "fiv_ros/stage_reporter.h"

namespace fiv {

void StageReporter::init(ros::NodeHandle& nh, const std::string& stage) {
  stage_ = stage;
  pub_ = nh.advertise<fluid_in_video::StageStats>("stats", 50);
}

StageReporter::~StageReporter() {
  if (stage_.empty()) return;
  ROS_INFO("[fiv stats] %s: %u frames, %u dropped, %.1f ms/frame mean", stage_.c_str(), processed_, dropped_,
           processed_ ? total_ms_ / processed_ : 0.0);
}

void StageReporter::begin() { start_ = std::chrono::steady_clock::now(); }

void StageReporter::done(const ros::Time& stamp, float* ms_out) {
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  if (ms_out) *ms_out = static_cast<float>(ms);
  done(stamp, ms);
}

void StageReporter::done(const ros::Time& stamp, double ms) {
  ++processed_;
  total_ms_ += ms;
  publish(stamp, static_cast<float>(ms));
}

void StageReporter::dropped(const ros::Time& stamp, const std::string& reason) {
  ++dropped_;
  publish(stamp, 0.f, reason);
}

void StageReporter::publish(const ros::Time& stamp, float ms, const std::string& drop_reason) {
  if (!pub_) return;
  fluid_in_video::StageStats msg;
  msg.header.stamp = stamp;
  msg.stage = stage_;
  msg.processing_ms = ms;
  msg.frames_processed = processed_;
  msg.frames_dropped = dropped_;
  msg.drop_reason = drop_reason;
  pub_.publish(msg);
}

}  // namespace fiv
