// Collects a pipeline run's reports and, at shutdown, prints the one-screen run summary
// (run_summary.h: frames, frames with fluid, drops by stage and cause, the per-stage time table,
// where the video is), writes the table to ~output_file and the whole summary to ~summary_file.
// Listens to /fiv/stats (StageStats), /fiv/fluid/volume (VoxelGrid: does it hold fluid; its stamps
// and arrival times give the fluid's simulated time per wall time, each stamp gap capped by
// <~fluid_node, default fiv_fluid>/max_frame_sim_time) and ~written_topic (the video writer's acks).
#include "run_summary.h"
#include "tools/common/cli.h"

#include <fluid_in_video/StageStats.h>
#include <fluid_in_video/VoxelGrid.h>
#include <ros/ros.h>
#include <std_msgs/Header.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <string>

namespace {

class StatsSummary {
 public:
  StatsSummary(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    pnh.param<std::string>("output_file", output_file_, "");
    pnh.param<std::string>("summary_file", summary_file_, "");
    pnh.param<std::string>("video", s_.video, "");
    std::string written_topic, volume_topic;
    pnh.param<std::string>("written_topic", written_topic, "fiv_video_writer/written");
    pnh.param<std::string>("volume_topic", volume_topic, "fluid/volume");
    // The fluid's cap on the time one state simulates (its private parameter, 0 = none).
    std::string fluid_node;
    pnh.param<std::string>("fluid_node", fluid_node, "fiv_fluid");
    nh.param(fluid_node + "/max_frame_sim_time", s_.max_frame_sim_time, 0.0);
    s_.table_file = output_file_;
    stats_sub_ = nh.subscribe("stats", 200, &StatsSummary::onStats, this);
    volume_sub_ = nh.subscribe(volume_topic, 5, &StatsSummary::onVolume, this);
    written_sub_ = nh.subscribe(written_topic, 100, &StatsSummary::onWritten, this);
    start_ = last_ = std::chrono::steady_clock::now();
  }

  void write() {
    s_.wall_s = std::chrono::duration<double>(last_ - start_).count();
    const std::string summary = fiv::formatRunSummary(s_);
    ROS_INFO_STREAM("[fiv summary]\n" << summary);
    if (!output_file_.empty()) writeFile(output_file_, fiv::formatStageTable(s_));
    if (!summary_file_.empty()) writeFile(summary_file_, summary);
  }

 private:
  static void writeFile(const std::string& path, const std::string& text) {
    std::ofstream f(path);
    if (!(f << text)) ROS_ERROR("fiv_stats_summary: cannot write %s", path.c_str());
  }
  void onStats(const fluid_in_video::StageStats& msg) {
    const bool dropped_now = msg.frames_dropped > dropped_seen_[msg.stage];
    dropped_seen_[msg.stage] = std::max(dropped_seen_[msg.stage], msg.frames_dropped);
    s_.addStats(msg.stage, msg.frames_processed, msg.frames_dropped, msg.processing_ms, dropped_now, msg.drop_reason);
    last_ = std::chrono::steady_clock::now();
  }
  void onVolume(const fluid_in_video::VoxelGrid& msg) {
    if (!volume_stamps_.insert(msg.header.stamp).second) return;  // one per frame
    ++s_.fluid_grids;
    if (!fiv::gridHoldsFluid(msg.quantity, msg.data)) return;
    ++s_.fluid_frames;
    s_.fluid_states.emplace_back(msg.header.stamp.toSec(),
                                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }
  void onWritten(const std_msgs::Header& msg) {
    if (written_stamps_.insert(msg.stamp).second) ++s_.written;
  }

  std::string output_file_, summary_file_;
  ros::Subscriber stats_sub_, volume_sub_, written_sub_;
  fiv::RunSummary s_;
  std::map<std::string, unsigned> dropped_seen_;
  std::set<ros::Time> volume_stamps_, written_stamps_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "fiv_stats_summary");  // removes the name:=value remappings from argv
  fiv::cli::Parser cli("fiv_stats_summary",
                       "usage: rosrun fluid_in_video fiv_stats_summary [_output_file:=stats.md] [_summary_file:=summary.txt]"
                       " [_video:=out.mp4]\n"
                       "  Collects /fiv/stats, /fiv/fluid/volume and the video writer's acks during a run; at shutdown\n"
                       "  prints the run summary (pipeline.launch starts it).\n");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  ros::NodeHandle nh, pnh("~");
  StatsSummary summary(nh, pnh);
  ros::spin();  // until the launch shuts down (SIGINT)
  summary.write();
  return 0;
}
