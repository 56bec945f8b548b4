// The compositor's input synchronisation by stamp (ROS-free; the nodelet holds messages in it):
// a frame waits for the inputs with its own stamp, only from streams that have delivered before
// (no fluid node = no waiting) and at most a timeout of wall time; then the newest older inputs
// are used. A frame an upstream stage dropped gets no inputs: it stops waiting at once. Frames
// leave in the order they came.
//
//   CompositorSync<Frame, Depth, Volume, Surface> sync(options);
//   sync.depths.add(stamp, depth);            // the inputs as they come, then
//   sync.flush(now, render);                  // render(frame, stamp, timed_out) for every frame
//   sync.done(stamp);                         // ready, oldest first; after it, older inputs go
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>

namespace fiv {
namespace render {

using StampNs = std::int64_t;  // a message stamp in nanoseconds (exact as a key)

// One input stream by stamp, its newest `keep` entries.
template <class T>
class StampedInputs {
 public:
  explicit StampedInputs(std::size_t keep) : keep_(keep) {}

  void add(StampNs stamp, T value) {
    entries_[stamp] = std::move(value);
    while (entries_.size() > keep_) entries_.erase(entries_.begin());
    active_ = true;
  }
  bool active() const { return active_; }  // delivered at least once
  // This stamp's entry; null if none.
  const T* at(StampNs stamp) const {
    const auto it = entries_.find(stamp);
    return it == entries_.end() ? nullptr : &it->second;
  }
  // The entry with this stamp, else the newest one before it; null if none.
  const T* atOrBefore(StampNs stamp) const {
    const auto it = entries_.upper_bound(stamp);
    return it == entries_.begin() ? nullptr : &std::prev(it)->second;
  }
  // A frame at `stamp` need not wait for this stream: it never delivered, the stamp is there,
  // or a newer one is (streams come in stamp order: the stamp will not come).
  bool settled(StampNs stamp) const { return !active_ || entries_.count(stamp) || newerThan(stamp); }
  bool newerThan(StampNs stamp) const { return !entries_.empty() && entries_.rbegin()->first > stamp; }
  // Forgets the entries before `stamp`; with keep_latest the newest one at or before it stays.
  void eraseBefore(StampNs stamp, bool keep_latest) {
    auto end = keep_latest ? entries_.upper_bound(stamp) : entries_.lower_bound(stamp);
    if (keep_latest && end != entries_.begin()) end = std::prev(end);
    entries_.erase(entries_.begin(), end);
  }
  std::size_t size() const { return entries_.size(); }

 private:
  std::size_t keep_;
  std::map<StampNs, T> entries_;
  bool active_ = false;
};

// The frames the chain's stages dropped, from their stats reports: such a stage publishes
// nothing for a dropped frame, so nothing downstream will come for it.
class UpstreamDrops {
 public:
  // stages: their names on stats, separated by white space.
  explicit UpstreamDrops(const std::string& stages = "", std::size_t keep = 1000) : keep_(keep) {
    std::istringstream in(stages);
    for (std::string s; in >> s;) stages_.insert(s);
  }

  // One stats report; true when it reports a dropped frame of a chain stage. A first report
  // counts as a drop when it has drops and no processing time (a dropped frame's report).
  bool observe(const std::string& stage, StampNs stamp, unsigned frames_dropped, double processing_ms) {
    if (!stages_.count(stage)) return false;
    const auto it = counts_.find(stage);
    const bool dropped = it == counts_.end() ? frames_dropped > 0 && processing_ms == 0.0 : frames_dropped > it->second;
    counts_[stage] = frames_dropped;
    if (!dropped) return false;
    stamps_.insert(stamp);
    while (stamps_.size() > keep_) stamps_.erase(stamps_.begin());
    return true;
  }
  bool dropped(StampNs stamp) const { return stamps_.count(stamp) > 0; }

 private:
  std::set<std::string> stages_;
  std::size_t keep_;
  std::map<std::string, unsigned> counts_;  // frames_dropped seen so far
  std::set<StampNs> stamps_;
};

// Frames waiting for their inputs, released oldest first.
template <class Frame>
class FrameQueue {
 public:
  FrameQueue(std::size_t max_waiting, double timeout_s) : max_waiting_(max_waiting), timeout_s_(timeout_s) {}

  // A frame arrived at wall time now_s (s). Beyond max_waiting the oldest ones stop waiting:
  // release(frame, stamp, false) at once (input faster than rendering: never dropped).
  template <class Release>
  void push(Frame frame, StampNs stamp, double now_s, Release release) {
    waiting_.push_back({std::move(frame), stamp, now_s});
    while (waiting_.size() > max_waiting_) {
      const Waiting w = std::move(waiting_.front());
      waiting_.pop_front();
      release(w.frame, w.stamp, false);
    }
  }
  // Releases the oldest frames while ready(stamp) or their wait is over: release(frame, stamp, timed_out).
  template <class Ready, class Release>
  void flush(double now_s, Ready ready, Release release) {
    while (!waiting_.empty()) {
      const bool timed_out = now_s - waiting_.front().arrived_s > timeout_s_;
      if (!timed_out && !ready(waiting_.front().stamp)) return;
      const Waiting w = std::move(waiting_.front());
      waiting_.pop_front();
      release(w.frame, w.stamp, timed_out);
    }
  }
  std::size_t size() const { return waiting_.size(); }

 private:
  struct Waiting {
    Frame frame;
    StampNs stamp;
    double arrived_s;
  };
  std::size_t max_waiting_;
  double timeout_s_;
  std::deque<Waiting> waiting_;
};

struct CompositorSyncOptions {
  bool wait_for_fluid = true;    // a frame waits for the fluid volume and surface with its stamp
  bool wait_for_depth = true;    // ... and for the depth with its stamp
  double timeout_s = 5.0;        // s (wall) longest wait
  std::size_t max_waiting = 10;  // frames
  std::string chain_stages;      // stages whose dropped frames get nothing downstream
};

// The compositor's inputs: a frame's own depth, the fluid (the newest liquid and smoke volume and
// liquid surface at or before the frame), the frames waiting for them and the chain's drops.
template <class Frame, class Depth, class Volume, class Surface>
class CompositorSync {
 public:
  explicit CompositorSync(const CompositorSyncOptions& o = CompositorSyncOptions())
      : drops(o.chain_stages), options_(o), frames_(o.max_waiting, o.timeout_s) {}

  // Whether a frame need not wait any longer for its inputs.
  bool ready(StampNs s) const {
    return drops.dropped(s) ||
           ((!options_.wait_for_fluid || (volumeSettled(s) && surfaces.settled(s))) &&
            (!options_.wait_for_depth || depths.settled(s)));
  }
  template <class Release>
  void push(Frame frame, StampNs stamp, double now_s, Release release) {
    frames_.push(std::move(frame), stamp, now_s, release);
  }
  template <class Release>
  void flush(double now_s, Release release) {
    frames_.flush(now_s, [this](StampNs s) { return ready(s); }, release);
  }
  // A frame is out: the inputs before it are no longer needed (the newest fluid at or before it
  // stays; the newest depth too with keep_latest_depth, for a live frame that has none of its own).
  void done(StampNs stamp, bool keep_latest_depth = false) {
    depths.eraseBefore(stamp, keep_latest_depth);
    liquid.eraseBefore(stamp, true);
    smoke.eraseBefore(stamp, true);
    surfaces.eraseBefore(stamp, true);
  }
  // Liquid and smoke volumes count as one stream: a frame's volume is either (or both).
  bool volumeSettled(StampNs s) const {
    return (!liquid.active() && !smoke.active()) || liquid.at(s) || smoke.at(s) || liquid.newerThan(s) ||
           smoke.newerThan(s);
  }
  // Volumes have come, but none with this stamp.
  bool volumeMissing(StampNs s) const { return (liquid.active() || smoke.active()) && !liquid.at(s) && !smoke.at(s); }

  StampedInputs<Depth> depths{30};
  StampedInputs<Volume> liquid{10};  // level sets
  StampedInputs<Volume> smoke{10};   // densities
  StampedInputs<Surface> surfaces{10};
  UpstreamDrops drops;

 private:
  CompositorSyncOptions options_;
  FrameQueue<Frame> frames_;
};

}  // namespace render
}  // namespace fiv
