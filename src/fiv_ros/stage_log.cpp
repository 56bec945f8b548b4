#include "fiv_ros/stage_log.h"

#include <algorithm>
#include <cstdio>

namespace fiv {

void StageLog::write(StageNote::Level level, bool repeats, const std::string& text) {
  if (repeats) {
    std::string key = text;
    key.erase(std::remove_if(key.begin(), key.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; }),
              key.end());
    const ros::WallTime now = ros::WallTime::now();
    auto it = last_.find(key);
    if (it != last_.end() && (now - it->second).toSec() < throttle_s_) return;
    last_[key] = now;
  }
  const std::string line = stage_ + ": " + text;
  switch (level) {
    case StageNote::Level::kDebug: ROS_DEBUG_NAMED(name_, "%s", line.c_str()); break;
    case StageNote::Level::kInfo: ROS_INFO_NAMED(name_, "%s", line.c_str()); break;
    case StageNote::Level::kWarn: ROS_WARN_NAMED(name_, "%s", line.c_str()); break;
    case StageNote::Level::kError: ROS_ERROR_NAMED(name_, "%s", line.c_str()); break;
  }
}

void StageLog::log(const StageReport& report, double stamp) {
  for (const StageNote& n : report.notes) write(n.level, n.repeats, n.text);
  if (report.dropped()) {
    char head[64];
    std::snprintf(head, sizeof(head), "frame at %.3f dropped: ", stamp);
    write(StageNote::Level::kError, true, head + report.reason);
  }
}

}  // namespace fiv
