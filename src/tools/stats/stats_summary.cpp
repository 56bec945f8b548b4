// Collects /fiv/stats (fluid_in_video/StageStats) during a run and, at shutdown, prints a
// per-stage table (frames, drops, mean/max ms per frame) and writes it to ~output_file.
#include "tools/common/cli.h"

#include <fluid_in_video/StageStats.h>
#include <ros/ros.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace {

struct StageTotals {
  unsigned frames = 0;
  unsigned dropped = 0;
  double total_ms = 0.0;
  double max_ms = 0.0;
};

class StatsSummary {
 public:
  explicit StatsSummary(ros::NodeHandle& nh, const std::string& output_file) : output_file_(output_file) {
    sub_ = nh.subscribe("/fiv/stats", 200, &StatsSummary::onStats, this);
    start_ = std::chrono::steady_clock::now();
  }

  std::string table() const {
    std::ostringstream out;
    const double wall_s = std::chrono::duration<double>(last_ - start_).count();
    out << "| stage | frames | dropped | mean ms/frame | max ms/frame |\n|---|---|---|---|---|\n";
    for (const auto& kv : stages_) {
      const StageTotals& t = kv.second;
      char line[256];
      std::snprintf(line, sizeof(line), "| %s | %u | %u | %.1f | %.1f |\n", kv.first.c_str(), t.frames, t.dropped,
                    t.frames ? t.total_ms / t.frames : 0.0, t.max_ms);
      out << line;
    }
    out << "\nwall time from the first to the last report: " << wall_s << " s\n";
    return out.str();
  }

  void write() const {
    const std::string t = table();
    ROS_INFO_STREAM("[fiv stats] per-stage summary\n" << t);
    if (output_file_.empty()) return;
    std::ofstream f(output_file_);
    if (!f) {
      ROS_ERROR("stats_summary: cannot write %s", output_file_.c_str());
      return;
    }
    f << t;
  }

 private:
  void onStats(const fluid_in_video::StageStats& msg) {
    StageTotals& t = stages_[msg.stage];
    // frames_processed / frames_dropped are running counts of the stage: keep the latest.
    t.frames = std::max(t.frames, msg.frames_processed);
    t.dropped = std::max(t.dropped, msg.frames_dropped);
    if (msg.processing_ms > 0.f) {
      t.total_ms += msg.processing_ms;
      t.max_ms = std::max(t.max_ms, double(msg.processing_ms));
    }
    last_ = std::chrono::steady_clock::now();
  }

  std::string output_file_;
  ros::Subscriber sub_;
  std::map<std::string, StageTotals> stages_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "fiv_stats_summary");  // removes the name:=value remappings from argv
  fiv::cli::Parser cli("fiv_stats_summary",
                       "usage: rosrun fluid_in_video fiv_stats_summary [_output_file:=stats.md]\n"
                       "  Collects /fiv/stats during a run; at shutdown prints the per-stage table and writes it to\n"
                       "  ~output_file (pipeline.launch starts it).\n");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  ros::NodeHandle nh, pnh("~");
  std::string output_file;
  pnh.param<std::string>("output_file", output_file, "");
  StatsSummary summary(nh, output_file);
  ros::spin();  // until the launch shuts down (SIGINT)
  summary.write();
  return 0;
}
