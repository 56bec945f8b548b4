#include "fiv_ros/stage_front_end.h"

namespace fiv {

void StageFrontEnd::init(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name,
                         const std::string& stage) {
  stage_ = stage;
  log_.init(node_name, stage);
  reporter_.init(nh, stage);
  diagnostics_.init(nh, pnh, node_name, stage);
}

void StageFrontEnd::begin() { reporter_.begin(); }

bool StageFrontEnd::report(const StageReport& report, const ros::Time& stamp) {
  log_.log(report, stamp.toSec());
  if (report.dropped()) {
    reporter_.dropped(stamp, report.reason);
    diagnostics_.dropped(stamp, report.reason);
    return false;
  }
  float ms = 0.f;
  reporter_.done(stamp, &ms);
  diagnostics_.done(stamp, ms);
  return true;
}

void StageFrontEnd::drop(const ros::Time& stamp, const std::string& why) {
  StageReport r;
  r.drop(why);
  report(r, stamp);
}

void StageFrontEnd::skipped(const ros::Time& stamp, const std::string& why) {
  reporter_.dropped(stamp, why);
  diagnostics_.dropped(stamp, why);
}

void StageFrontEnd::noOutput(const StageReport& report, const ros::Time& stamp, const std::string& why) {
  log_.log(report, stamp.toSec());
  reporter_.dropped(stamp, why);
  diagnostics_.done(stamp, 0.0);
}

}  // namespace fiv
