// Live input (pipeline.launch live:=true sets the namespace's `live` parameter): a stage slower
// than its input runs the newest complete frame instead of a backlog, so the stages after it
// (the fluid most of all) get recent frames at the rate the stage can give them. A frame's
// callback only keeps its work as the one waiting (common/newest_slot.h) and returns, so the
// synchroniser sees every message; the stage runs on this object's thread. A frame replaced
// before it ran is reported dropped on fiv/stats (the compositor stops waiting for it; no error
// line). Offline (lockstep) every frame runs at once, in order, in the callback, as before.
//   newest_.init(nh, &front_, &mutex_);                 // mutex_: what the work locks
//   sub.subscribe(nh, topic, newest_.queueSize(2));     // live: no input dropped before the match
//   void callback(msgs...) { newest_.submit(stamp, [=] { process(msgs...); }); }
// Declare it last among the nodelet's members: it stops its thread before the others go.
#pragma once

#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/common/newest_slot.h"

#include <ros/ros.h>

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace fiv {

class NewestFrame {
 public:
  NewestFrame() = default;
  ~NewestFrame();  // the frame running finishes, the one waiting is not run
  NewestFrame(const NewestFrame&) = delete;
  NewestFrame& operator=(const NewestFrame&) = delete;
  // Live, the thread is named after the stage (fiv:<stage>: top -H, perf, the live bench's threads.md).
  void init(ros::NodeHandle& nh, StageFrontEnd* front, std::mutex* guard);
  bool live() const { return live_; }
  // A subscriber queue: `offline` as it is; live at least the namespace's `live_queue_size`
  // (default 30 messages).
  uint32_t queueSize(uint32_t offline) const;
  void submit(const ros::Time& stamp, std::function<void()> work);

 private:
  void loop();

  bool live_ = false;
  int live_queue_size_ = 30;
  StageFrontEnd* front_ = nullptr;
  std::mutex* guard_ = nullptr;
  NewestSlot<ros::Time> slot_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool pending_ = false, stop_ = false;
  std::vector<ros::Time> replaced_;  // to report, from the thread
  std::thread thread_;
};

}  // namespace fiv
