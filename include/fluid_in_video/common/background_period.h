// Which received pairs are the empty scene (paper §3.1), decided by header stamp rather than by
// counting received pairs (live mode: dropped pairs are not replaced by foreground ones).
// Shared by the segmentation and stereo stages.
//
// The background period is the first `frames` frames of the sequence: the stamps in
// [t0, t0 + (frames - 0.5) * period), t0 being the earliest stamp seen when the first pair
// arrives (that pair's, or a camera_info's of an earlier, dropped pair), or [t0, t0 + duration)
// when `duration` > 0. The frame period is `frame_period` when > 0, else estimated as the
// mean of the one-frame gaps between distinct stamps seen so far: the received pairs' stamps and any
// other stamp of the sequence fed to observe() (the ROS front end feeds the camera_info stamps,
// which are tiny messages and arrive even when the image pairs are dropped by a slow subscriber).
//
// So when pairs 2 and 3 of 5 are dropped, pairs 1, 4, 5 are background (3 < 5: the caller warns
// and builds the model from those 3) and pair 6 is foreground. Limitation, documented in
// docs/segmentation.md: with no camera_info and no frame_period, if every pair between the first
// and the k-th is dropped, the only gap seen is k periods and the k-th pair counts as the 2nd;
// set frame_period (or duration) for live sources that may drop at start-up.
#pragma once

#include "fluid_in_video/common/input_signature.h"
#include "fluid_in_video/common/param_list.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace fiv {

struct BackgroundPeriodParams {
  int frames = 5;             // frames of the empty scene at the start of the sequence
  double frame_period = 0.0;  // s, 0 = estimated from the stamps
  double duration = 0.0;      // s after the first stamp, 0 = frames x period
  std::string validate() const {
    if (frames < 1) return "background_frames must be >= 1";
    if (!(frame_period >= 0)) return "frame_period must be >= 0";
    if (!(duration >= 0)) return "background_duration must be >= 0";
    return std::string();
  }
};

inline void describeBackgroundPeriod(BackgroundPeriodParams* p, ParamList* list) {
  list->add("background_frames", &p->frames, "frames", ParamList::atLeast(1),
            "frames of the empty scene at the start of the sequence (by stamp)");
  list->add("frame_period", &p->frame_period, "s", ParamList::atLeast(0),
            "time between frames, 0 = estimated from the stamps");
  list->add("background_duration", &p->duration, "s", ParamList::atLeast(0),
            "time after the first stamp that is background, 0 = background_frames x frame period");
}

// Where a stage's background survived an earlier instance of it (a respawned node starting
// mid-sequence must not learn the background from foreground frames): the stamps of the
// background period, the file prefix of the saved data and the input it was learned from. A
// stage restores it only for the same input (a later pair and a matching signature); another
// input (a second bag on the same roscore, with later stamps) learns its own.
struct BackgroundRecord {
  bool valid = false;
  double start = 0.0, end = 0.0;  // s, first and last background stamp
  int count = 0;                  // background frames used
  std::string path;               // file prefix of the saved data
  InputSignature signature;       // of the first background pair (empty parts are not compared)
};

class BackgroundPeriod {
 public:
  enum class Decision { kBackground, kForeground };

  explicit BackgroundPeriod(const BackgroundPeriodParams& p = BackgroundPeriodParams()) : p_(p) {}

  // A stamp that exists in the sequence (camera_info, a dropped pair...): sharpens the period.
  void observe(double t) {
    if (!(t > 0)) return;  // an unset stamp (a static camera_info) says nothing about the period
    if (!(earliest_ > 0) || t < earliest_) earliest_ = t;
    for (double s : recent_)
      if (std::fabs(t - s) <= kSameStamp) return;  // already seen (a pair and its camera_info)
    for (double s : recent_) {
      gaps_.push_back(std::fabs(t - s));
      if (gaps_.size() > kGaps) gaps_.pop_front();
    }
    recent_.push_back(t);
    if (recent_.size() > kRecent) recent_.pop_front();
    // Period: the mean of the gaps under 1.5x the smallest (one-frame gaps: robust to stamp
    // jitter, which makes the smallest gap alone too short; multi-frame gaps are left out).
    double g = INFINITY;
    for (double d : gaps_) g = std::min(g, d);
    double sum = 0;
    int n = 0;
    for (double d : gaps_)
      if (d < 1.5 * g) sum += d, ++n;
    period_ = n > 0 ? sum / n : 0.0;
  }

  // A received pair: background (count it, add it to the model) or foreground. Once the period
  // is closed (close(), or a foreground pair), every pair is foreground.
  Decision classify(double t) {
    observe(t);
    if (closed_) return Decision::kForeground;
    if (!started_) {
      started_ = true;
      t0_ = earliest_ > 0 ? std::min(t, earliest_) : t;  // camera_info of dropped first pairs counts
    }
    if (received_ >= p_.frames || !(t < t0_ + endOffset())) return Decision::kForeground;
    ++received_;
    return Decision::kBackground;
  }

  // True when the model should be built now: all `frames` background pairs received.
  bool complete() const { return !closed_ && received_ >= p_.frames; }
  void close() { closed_ = true; }
  bool closed() const { return closed_; }
  bool started() const { return started_; }
  int received() const { return received_; }
  double start() const { return t0_; }
  // Seconds after start() where the period ends (infinite while the period is unknown).
  double endOffset() const {
    if (p_.duration > 0) return p_.duration;
    const double T = p_.frame_period > 0 ? p_.frame_period : period_;
    if (!(T > 0)) return INFINITY;  // a single stamp seen: it is the first frame
    return (p_.frames - 0.5) * T;
  }
  double period() const { return p_.frame_period > 0 ? p_.frame_period : period_; }
  const BackgroundPeriodParams& params() const { return p_; }

 private:
  static constexpr double kSameStamp = 1e-6;  // s: stamps closer are the same frame
  static constexpr std::size_t kRecent = 16;  // stamps kept for the period estimate
  BackgroundPeriodParams p_;
  static constexpr std::size_t kGaps = 64;
  std::deque<double> recent_, gaps_;
  double period_ = 0.0;
  double t0_ = 0.0;
  double earliest_ = 0.0;  // earliest stamp observed (0 = none)
  bool started_ = false, closed_ = false;
  int received_ = 0;
};

// Stamps that arrive on another thread than the frames (camera_info) wait here (that callback
// never waits for a running stage) and reach the period with the next frame.
class CameraStampInbox {
 public:
  void push(double stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stamps_.size() < 256) stamps_.push_back(stamp);
  }
  void drainInto(BackgroundPeriod* period) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (double s : stamps_) period->observe(s);
    stamps_.clear();
  }

 private:
  std::mutex mutex_;
  std::vector<double> stamps_;
};

}  // namespace fiv
