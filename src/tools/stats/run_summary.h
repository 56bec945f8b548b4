// What fiv_stats_summary keeps of a pipeline run, and the one-screen summary it prints at the end
// (frames, frames with fluid, drops by stage and cause, the per-stage time table, where the video is).
// ROS-free: unit-tested in test/core/tools/test_run_summary.cpp.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace fiv {

struct StageTotals {
  unsigned frames = 0;   // processed (the stage's running count)
  unsigned dropped = 0;  // dropped (the stage's running count)
  double total_ms = 0.0;
  double max_ms = 0.0;
  std::map<std::string, unsigned> drop_reasons;  // reason -> frames ("unspecified" when none given)
};

struct RunSummary {
  std::map<std::string, StageTotals> stages;  // by StageStats.stage
  size_t fluid_grids = 0;   // /fiv/fluid/volume messages seen
  size_t fluid_frames = 0;  // ... of which hold fluid (gridHoldsFluid)
  size_t written = 0;       // frames the video writer acknowledged
  std::string video;        // path of the video file
  std::string table_file;   // where the per-stage table was written (empty: nowhere)
  double wall_s = 0.0;      // first to last report
  // The fluid's states that hold fluid: (stamp s, wall s when it came), one per stamp. Each state
  // simulates its stamp gap, at most max_frame_sim_time (the fluid's cap; 0 = none).
  std::vector<std::pair<double, double>> fluid_states;
  double max_frame_sim_time = 0.0;

  // One StageStats message: running counts, this frame's time, and the drop reason if dropped.
  void addStats(const std::string& stage, unsigned processed, unsigned dropped, double ms, bool this_frame_dropped,
                const std::string& reason);
  // Simulated s (the stamp gaps between the fluid's states, each at most max_frame_sim_time) and the
  // wall s between the first and the last state; both 0 with fewer than two states.
  void fluidPace(double* simulated_s, double* wall_s) const;
  // Frames of the run: the player's (acked + given up) when it reports, else the largest stage count.
  size_t frames() const;
};

// Whether a fluid grid holds fluid: a level set with a negative sample (inside the liquid), or a
// density grid with a sample above `min_density`.
bool gridHoldsFluid(const std::string& quantity, const std::vector<float>& data, float min_density = 1e-6f);

// The per-stage Markdown table (stats.md): frames, dropped, mean / max ms per frame, and the wall time.
std::string formatStageTable(const RunSummary& s);
// The end-of-run summary: frames, frames with fluid, the fluid's simulated time per wall time, drops
// by stage and cause, the table, the video.
std::string formatRunSummary(const RunSummary& s);

}  // namespace fiv
