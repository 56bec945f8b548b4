// One frame waiting to run, the newest: what a live stage keeps while it is busy
// (fiv_ros/newest_frame.h). put() keeps a frame's work, says which frame it replaced (that one
// will not run) and whether a run must be scheduled (none is pending yet); take() hands the
// waiting work over (empty when none waits) and lets the next put() schedule again.
#pragma once

#include <functional>
#include <mutex>
#include <utility>

namespace fiv {

template <class Stamp>
class NewestSlot {
 public:
  struct Put {
    bool replaced = false;  // a frame was waiting: it is given up
    Stamp replaced_stamp{};
    bool schedule = false;  // no run pending: the caller schedules one
  };

  Put put(const Stamp& stamp, std::function<void()> work) {
    std::lock_guard<std::mutex> lock(mutex_);
    Put p;
    p.replaced = static_cast<bool>(work_);
    p.replaced_stamp = stamp_;
    p.schedule = !scheduled_;
    scheduled_ = true;
    stamp_ = stamp;
    work_ = std::move(work);
    return p;
  }

  std::function<void()> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    scheduled_ = false;
    return std::exchange(work_, nullptr);
  }

 private:
  std::mutex mutex_;
  bool scheduled_ = false;
  Stamp stamp_{};
  std::function<void()> work_;
};

}  // namespace fiv
