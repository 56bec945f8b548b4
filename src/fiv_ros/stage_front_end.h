// What every stage nodelet does around its stage's process() call (common/stage.h): the notes and
// the drop reason to rosconsole (stage_log.h), the frame counted and published on fiv/stats
// (stage_reporter.h: the lockstep gate and the compositor read it) and on /diagnostics
// (stage_diagnostics.h).
//   front_.begin();                       // a frame arrived
//   const auto out = stage_->process(in);
//   if (!front_.report(out, stamp)) return;   // dropped: logged and counted
#pragma once

#include "fiv_ros/stage_diagnostics.h"
#include "fiv_ros/stage_log.h"
#include "fiv_ros/stage_reporter.h"
#include "fluid_in_video/common/stage.h"

#include <ros/ros.h>

#include <string>

namespace fiv {

class StageFrontEnd {
 public:
  // node_name: the nodelet's name (logger, diagnostics); stage: the name on fiv/stats.
  void init(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name, const std::string& stage);
  const std::string& stage() const { return stage_; }

  void begin();
  // Logs the report; counts the frame done, or dropped with its reason. True when not dropped.
  bool report(const StageReport& report, const ros::Time& stamp);
  // A frame the nodelet could not give to its stage (conversion, missing input).
  void drop(const ros::Time& stamp, const std::string& why);
  // A frame without output (the visual hull's background frames): its notes logged, reported on
  // fiv/stats with `why` and not counted as processed (the lockstep gate takes a processed frame
  // for one with output), no error line.
  // A frame not run by choice (live: a newer one replaced it, newest_frame.h): reported dropped on
  // fiv/stats and /diagnostics with `why`, no error line.
  void skipped(const ros::Time& stamp, const std::string& why);
  void noOutput(const StageReport& report, const ros::Time& stamp, const std::string& why);
  void info(const std::string& text) { log_.note(StageNote::Level::kInfo, text); }
  void warn(const std::string& text, bool repeats = false) { log_.note(StageNote::Level::kWarn, text, repeats); }
  void error(const std::string& text, bool repeats = false) { log_.note(StageNote::Level::kError, text, repeats); }

 private:
  std::string stage_;
  StageLog log_;
  StageReporter reporter_;
  StageDiagnostics diagnostics_;
};

}  // namespace fiv
