// What every stage returns with its output (the stage layer: segmentation_stage.h,
// stereo_stage.h, scene_flow_stage.h, completion_stage.h, fluid_stage.h, compositor_stage.h).
//
// A stage is a class built from one Params struct:
//   Output process(const Input&)          one frame; Output derives from StageReport
//   std::string updateParams(const Params&)  live change: empty, or why it was refused (kept)
//   void reset()                          a new sequence: every state over time forgotten
// The stage owns its policies over time (background period, failure policy, gap resets); the
// front ends (nodelets, the offline pipeline) only convert, call and pass the output on.
#pragma once

#include <string>
#include <vector>

namespace fiv {

enum class StageStatus {
  kOk,          // processed: the output is this frame's result
  kBackground,  // a frame of the empty scene: used for the background model, output empty
  kDropped,     // not processed: `reason` says why (the output may still carry a fallback)
};

const char* toString(StageStatus status);

// A note's text: a printf format with up to four numbers (each passed as a double).
std::string formatNote(const char* format, double a = 0, double b = 0, double c = 0, double d = 0);

// A line the front end should log (the stage itself never logs).
struct StageNote {
  enum class Level { kDebug, kInfo, kWarn, kError };
  Level level = Level::kInfo;
  bool repeats = false;  // may come every frame: throttle it
  std::string text;
};

struct StageReport {
  StageStatus status = StageStatus::kOk;
  std::string reason;            // kDropped: why
  std::vector<StageNote> notes;  // in order

  bool dropped() const { return status == StageStatus::kDropped; }
  void drop(std::string why) {
    status = StageStatus::kDropped;
    reason = std::move(why);
  }
  void note(StageNote::Level level, std::string text, bool repeats = false) {
    notes.push_back({level, repeats, std::move(text)});
  }
  void info(std::string text) { note(StageNote::Level::kInfo, std::move(text)); }
  void warn(std::string text, bool repeats = false) { note(StageNote::Level::kWarn, std::move(text), repeats); }
  void error(std::string text, bool repeats = false) { note(StageNote::Level::kError, std::move(text), repeats); }
  void debug(std::string text) { note(StageNote::Level::kDebug, std::move(text), true); }
};

}  // namespace fiv
