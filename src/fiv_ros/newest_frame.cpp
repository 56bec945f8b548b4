#include "fiv_ros/newest_frame.h"

#include <pthread.h>

#include <algorithm>
#include <string>

namespace fiv {

NewestFrame::~NewestFrame() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void NewestFrame::init(ros::NodeHandle& nh, StageFrontEnd* front, std::mutex* guard) {
  front_ = front;
  guard_ = guard;
  nh.param("live", live_, false);
  nh.param("live_queue_size", live_queue_size_, live_queue_size_);
  if (!live_) return;
  front_->info("live: the newest complete frame runs next (a frame that comes in while one waits replaces it)");
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), ("fiv:" + front_->stage()).substr(0, 15).c_str());  // at most 15 characters
    loop();
  });
}

uint32_t NewestFrame::queueSize(uint32_t offline) const {
  return live_ ? std::max<uint32_t>(offline, static_cast<uint32_t>(std::max(1, live_queue_size_))) : offline;
}

void NewestFrame::submit(const ros::Time& stamp, std::function<void()> work) {
  if (!live_) return work();
  const NewestSlot<ros::Time>::Put p = slot_.put(stamp, std::move(work));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (p.replaced) replaced_.push_back(p.replaced_stamp);
    pending_ = true;
  }
  wake_.notify_one();
}

void NewestFrame::loop() {
  while (true) {
    std::vector<ros::Time> replaced;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || pending_; });
      if (stop_) return;
      pending_ = false;
      replaced.swap(replaced_);
    }
    if (!replaced.empty()) {
      std::lock_guard<std::mutex> lock(*guard_);
      for (const ros::Time& t : replaced) front_->skipped(t, "live: a newer frame came in");
    }
    if (std::function<void()> work = slot_.take()) work();
  }
}

}  // namespace fiv
