// A stage's health on /diagnostics (diagnostic_updater), one status "<node>: frames" a second:
// the frame rate (wall, last window), the last stamp, frames done and dropped with the last
// reason, and the processing time against the time budget: the input's frame interval (from the
// stamps), the most a frame may take for a live run to keep up. Levels: WARN when frames were
// dropped in the window or the mean processing time is over the budget, ERROR when every frame of
// the window was dropped, STALE before the first frame. config/diagnostics.yaml groups them.
//   diag_.init(nh, pnh, getName(), "segmentation");
//   diag_.done(stamp, ms);  diag_.dropped(stamp, why);
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>

#include <deque>
#include <memory>
#include <mutex>
#include <string>

namespace fiv {

class StageDiagnostics {
 public:
  void init(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name, const std::string& stage,
            double window_s = 10.0);
  void done(const ros::Time& stamp, double ms);
  void dropped(const ros::Time& stamp, const std::string& why);

 private:
  struct Frame {
    double wall = 0.0;   // s, when it was reported
    double stamp = 0.0;  // s, its header stamp
    double ms = 0.0;     // processing (0 when dropped)
    bool dropped = false;
  };
  void add(const Frame& f);
  void fill(diagnostic_updater::DiagnosticStatusWrapper& status);

  std::mutex mutex_;  // frames come on the nodelet's threads, the report on a wall timer
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer timer_;
  bool task_added_ = false;  // on the timer's thread only
  std::string stage_;
  double window_s_ = 10.0;
  std::deque<Frame> frames_;  // the window
  unsigned long done_ = 0, dropped_ = 0;
  double last_stamp_ = 0.0, last_ms_ = 0.0;
  std::string last_reason_;
  double last_reason_stamp_ = 0.0;
};

}  // namespace fiv
