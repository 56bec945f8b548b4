// Where a stage's background model survives its own node (a respawned node starts
// mid-sequence and must not learn the background from foreground frames). When a nodelet has
// built its background (segmentation: the empty pairs; stereo: the background disparity), it
// writes the data to files under `background_cache_dir` and a record on the parameter server,
// in its private namespace (the master outlives a respawned node):
//   ~background_record/start, ~background_record/end   first and last background stamp (s)
//   ~background_record/count                           background pairs used
//   ~background_record/path                            file prefix of the saved data (this run's log folder)
//   ~background_record/calibration, ~background_record/thumbnail   the input's signature
//                                                      (input_signature.h; absent = not compared)
// A node that (re)starts and whose first pair is later than `end` and of the same input (the
// signature matches) restores from those files. A first pair at or before `end` means the
// sequence restarted (a new run, a looped bag), another signature another input (a second bag on
// the same roscore): the background is learned again and the record replaced.
#pragma once

#include "fluid_in_video/common/background_period.h"

#include <ros/ros.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fiv {

inline BackgroundRecord readBackgroundRecord(const ros::NodeHandle& pnh) {
  BackgroundRecord r;
  r.valid = pnh.getParam("background_record/start", r.start) && pnh.getParam("background_record/end", r.end) &&
            pnh.getParam("background_record/count", r.count) && pnh.getParam("background_record/path", r.path);
  pnh.getParam("background_record/calibration", r.signature.calibration);
  std::vector<double> thumbnail;
  if (pnh.getParam("background_record/thumbnail", thumbnail)) thumbnailFromList(thumbnail, &r.signature.thumbnail);
  return r;
}

inline void writeBackgroundRecord(const ros::NodeHandle& pnh, const BackgroundRecord& r) {
  pnh.setParam("background_record/start", r.start);
  pnh.setParam("background_record/end", r.end);
  pnh.setParam("background_record/count", r.count);
  pnh.setParam("background_record/path", r.path);
  pnh.setParam("background_record/calibration", r.signature.calibration);
  pnh.setParam("background_record/thumbnail", thumbnailToList(r.signature.thumbnail));
}

// File prefix for this node's background data: <dir>/<node name with / as _>. dir "" means
// this run's ROS log folder, $ROS_LOG_DIR (or $ROS_HOME/log, ~/.ros/log) + /<run_id>/fluid_in_video:
// one folder per roscore (concurrent runs never share files) that `rosclean purge` removes.
// Creates the folder; "" with the reason in *error when it cannot.
inline std::string backgroundCachePrefix(std::string dir, const std::string& node_name, std::string* error) {
  if (dir.empty()) {
    const char* log = std::getenv("ROS_LOG_DIR");
    const char* home = std::getenv("ROS_HOME");
    const char* user = std::getenv("HOME");
    if (log) dir = log;
    else if (home) dir = std::string(home) + "/log";
    else dir = std::string(user ? user : "/tmp") + "/.ros/log";
    std::string run_id;
    if (ros::param::get("/run_id", run_id) && !run_id.empty()) dir += "/" + run_id;
    dir += "/fluid_in_video";
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    *error = "cannot create " + dir + ": " + ec.message();
    return std::string();
  }
  std::string name = node_name;
  for (char& c : name)
    if (c == '/') c = '_';
  return dir + "/" + name;
}

}  // namespace fiv
