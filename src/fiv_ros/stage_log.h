// A stage's notes and drop reasons (common/stage.h) to rosconsole: what a nodelet logs after
// each process() call. Repeating causes (same text without its numbers) are throttled per cause.
#pragma once

#include "fluid_in_video/common/stage.h"

#include <ros/console.h>
#include <ros/time.h>

#include <map>
#include <string>

namespace fiv {

class StageLog {
 public:
  // name: the nodelet's name (the logger), stage: the prefix of every line.
  void init(const std::string& name, const std::string& stage, double throttle_s = 10.0) {
    name_ = name;
    stage_ = stage;
    throttle_s_ = throttle_s;
  }
  // Logs the notes and, when dropped, the reason with the frame's stamp.
  void log(const StageReport& report, double stamp);
  // A line of the front end itself (conversion, missing input).
  void note(StageNote::Level level, const std::string& text, bool repeats = false) { write(level, repeats, text); }

 private:
  void write(StageNote::Level level, bool repeats, const std::string& text);
  std::string name_, stage_;
  double throttle_s_ = 10.0;
  std::map<std::string, ros::WallTime> last_;
};

}  // namespace fiv
