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
  // A frame done whose time the caller measured (work spread over several callbacks).
  void done(const ros::Time& stamp, double ms);
  // A frame that was not processed: counted, reported with `reason` (a few words, grouped by the
  // run summary; empty = "unspecified"); the caller logs the details.
  void dropped(const ros::Time& stamp, const std::string& reason = "");

  unsigned processed() const { return processed_; }

 private:
  void publish(const ros::Time& stamp, float ms, const std::string& drop_reason = "");

  ros::Publisher pub_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
  unsigned processed_ = 0;
  unsigned dropped_ = 0;
  double total_ms_ = 0.0;
};

}  // namespace fiv
