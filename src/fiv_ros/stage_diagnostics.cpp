#include "fiv_ros/stage_diagnostics.h"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace fiv {

namespace {

std::string num(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

void StageDiagnostics::init(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name,
                            const std::string& stage, double window_s) {
  stage_ = stage;
  window_s_ = window_s;
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, node_name);
  updater_->setHardwareID(stage);
  // Wall time: under the lockstep player sim time stands still while a stage works.
  // Nothing before sim time starts: a status stamped 0 makes the aggregator warn "No timestamp
  // set", and the updater publishes one ("Node starting up") as soon as a task is added.
  timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
    if (ros::Time::now().isZero()) return;
    if (!task_added_) updater_->add("frames", this, &StageDiagnostics::fill);
    task_added_ = true;
    updater_->force_update();
  });
}

void StageDiagnostics::done(const ros::Time& stamp, double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++done_;
  last_ms_ = ms;
  add({ros::WallTime::now().toSec(), stamp.toSec(), ms, false});
}

void StageDiagnostics::dropped(const ros::Time& stamp, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++dropped_;
  last_reason_ = why;
  last_reason_stamp_ = stamp.toSec();
  add({ros::WallTime::now().toSec(), stamp.toSec(), 0.0, true});
}

void StageDiagnostics::add(const Frame& f) {
  last_stamp_ = f.stamp;
  frames_.push_back(f);
  while (!frames_.empty() && frames_.front().wall < f.wall - window_s_) frames_.pop_front();
}

void StageDiagnostics::fill(diagnostic_updater::DiagnosticStatusWrapper& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = ros::WallTime::now().toSec();
  while (!frames_.empty() && frames_.front().wall < now - window_s_) frames_.pop_front();
  std::size_t n = frames_.size(), drops = 0, worked = 0;
  double ms_sum = 0.0;
  std::vector<double> stamps;
  for (const Frame& f : frames_) {
    if (f.dropped) ++drops;
    else ++worked, ms_sum += f.ms;
    stamps.push_back(f.stamp);
  }
  // The input's frame interval: the median step between the window's stamps (drops included).
  std::sort(stamps.begin(), stamps.end());
  std::vector<double> steps;
  for (std::size_t i = 1; i < stamps.size(); ++i)
    if (stamps[i] > stamps[i - 1]) steps.push_back(stamps[i] - stamps[i - 1]);
  double interval_ms = 0.0;
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    interval_ms = 1e3 * steps[steps.size() / 2];
  }
  const double mean_ms = worked ? ms_sum / worked : 0.0;
  const double rate = n >= 2 ? (n - 1) / std::max(1e-6, frames_.back().wall - frames_.front().wall) : 0.0;

  using Status = diagnostic_msgs::DiagnosticStatus;
  if (done_ + dropped_ == 0) {
    s.summary(Status::STALE, "no frame yet");
  } else if (n == 0) {
    s.summary(Status::OK, "idle: no frame in the last " + num("%.0f", window_s_) + " s");
  } else if (drops == n) {
    s.summary(Status::ERROR, "every frame of the last " + num("%.0f", window_s_) + " s dropped: " + last_reason_);
  } else if (drops > 0) {
    s.summaryf(Status::WARN, "%zu of %zu frames dropped in the last %.0f s: %s", drops, n, window_s_,
               last_reason_.c_str());
  } else if (interval_ms > 0.0 && mean_ms > interval_ms) {
    s.summaryf(Status::WARN, "over budget: %.1f ms per frame, frames every %.1f ms (a live input would be dropped)",
               mean_ms, interval_ms);
  } else if (n < 2) {
    s.summaryf(Status::OK, "1 frame in the last %.0f s, %.1f ms", window_s_, mean_ms);
  } else {
    s.summaryf(Status::OK, "%.2f Hz, %.1f ms per frame", rate, mean_ms);
  }
  s.add("stage", stage_);
  s.add("rate (Hz, wall, window)", n >= 2 ? num("%.2f", rate) : std::string("-"));
  s.add("last stamp (s)", num("%.6f", last_stamp_));
  s.add("frames processed", done_);
  s.add("frames dropped", dropped_);
  s.add("dropped in window", drops);
  s.add("last drop reason", last_reason_.empty() ? std::string("-") : last_reason_);
  s.add("last drop stamp (s)", last_reason_.empty() ? std::string("-") : num("%.6f", last_reason_stamp_));
  s.add("processing ms (last)", num("%.1f", last_ms_));
  s.add("processing ms (mean, window)", num("%.1f", mean_ms));
  s.add("budget ms (frame interval)", interval_ms > 0 ? num("%.1f", interval_ms) : std::string("-"));
  s.add("budget used (%)", interval_ms > 0 ? num("%.0f", 100.0 * mean_ms / interval_ms) : std::string("-"));
}

}  // namespace fiv
