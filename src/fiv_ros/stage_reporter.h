// Per-frame timing and drop counts of one stage, published on /fiv/stats (StageStats) and
// summarised in the log at shutdown. Every nodelet owns one.
#pragma once

#include <fluid_in_video/StageStats.h>
#include <ros/ros.h>

#include <chrono>
#include <string>

namespace fiv {

class StageReporter {
 public:
  StageReporter() = default;
  void init(ros::NodeHandle& nh, const std::string& stage);
  ~StageReporter();

  // Call when a frame starts / has been published.
  void begin();
  void done(const ros::Time& stamp, float* ms = nullptr);  // *ms: its processing time
  // A frame that was not processed: counted, reported; the caller logs the reason.
  void dropped(const ros::Time& stamp);

  unsigned processed() const { return processed_; }

 private:
  void publish(const ros::Time& stamp, float ms);

  ros::Publisher pub_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
  unsigned processed_ = 0;
  unsigned dropped_ = 0;
  double total_ms_ = 0.0;
};

}  // namespace fiv
