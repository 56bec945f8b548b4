#include "run_summary.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace fiv {

void RunSummary::addStats(const std::string& stage, unsigned processed, unsigned dropped, double ms,
                          bool this_frame_dropped, const std::string& reason) {
  StageTotals& t = stages[stage];
  // Running counts of the stage: keep the latest (messages may arrive out of order).
  t.frames = std::max(t.frames, processed);
  t.dropped = std::max(t.dropped, dropped);
  if (ms > 0) {
    t.total_ms += ms;
    t.max_ms = std::max(t.max_ms, ms);
  }
  if (this_frame_dropped) ++t.drop_reasons[reason.empty() ? "unspecified" : reason];
}

void RunSummary::fluidPace(double* simulated_s, double* wall_s) const {
  *simulated_s = *wall_s = 0.0;
  if (fluid_states.size() < 2) return;
  std::vector<std::pair<double, double>> by_stamp = fluid_states;
  std::sort(by_stamp.begin(), by_stamp.end());
  double first = by_stamp[0].second, last = first;
  for (std::size_t i = 1; i < by_stamp.size(); ++i) {
    const double gap = by_stamp[i].first - by_stamp[i - 1].first;
    *simulated_s += max_frame_sim_time > 0 ? std::min(gap, max_frame_sim_time) : gap;
    first = std::min(first, by_stamp[i].second);
    last = std::max(last, by_stamp[i].second);
  }
  *wall_s = last - first;
}

size_t RunSummary::frames() const {
  auto p = stages.find("player");
  if (p != stages.end()) return p->second.frames + p->second.dropped;
  size_t n = 0;
  for (const auto& kv : stages) n = std::max<size_t>(n, kv.second.frames + kv.second.dropped);
  return n;
}

bool gridHoldsFluid(const std::string& quantity, const std::vector<float>& data, float min_density) {
  if (quantity == "level_set") return std::any_of(data.begin(), data.end(), [](float v) { return v < 0.f; });
  return std::any_of(data.begin(), data.end(), [min_density](float v) { return v > min_density; });
}

std::string formatStageTable(const RunSummary& s) {
  std::ostringstream out;
  out << "| stage | frames | dropped | mean ms/frame | max ms/frame |\n|---|---|---|---|---|\n";
  for (const auto& kv : s.stages) {
    const StageTotals& t = kv.second;
    char line[256];
    std::snprintf(line, sizeof(line), "| %s | %u | %u | %.1f | %.1f |\n", kv.first.c_str(), t.frames, t.dropped,
                  t.frames ? t.total_ms / t.frames : 0.0, t.max_ms);
    out << line;
  }
  out << "\nwall time from the first to the last report: " << s.wall_s << " s\n";
  return out.str();
}

std::string formatRunSummary(const RunSummary& s) {
  std::ostringstream out;
  char line[512];
  const size_t frames = s.frames();
  std::snprintf(line, sizeof(line), "frames: %zu in %.1f s (%.2f frames/s), %zu written to the video\n", frames,
                s.wall_s, s.wall_s > 0 ? frames / s.wall_s : 0.0, s.written);
  out << line;
  if (s.fluid_grids) std::snprintf(line, sizeof(line), "frames with fluid: %zu of %zu\n", s.fluid_frames, frames);
  else std::snprintf(line, sizeof(line), "frames with fluid: none (no fluid grid published)\n");
  out << line;
  double sim = 0, wall = 0;
  s.fluidPace(&sim, &wall);
  if (wall > 0) {
    std::snprintf(line, sizeof(line),
                  "fluid simulated: %.1f s in %.1f s of wall time (%.2f simulated s per wall s), %zu states with fluid, "
                  "one every %.2f s\n",
                  sim, wall, sim / wall, s.fluid_states.size(), wall / double(s.fluid_states.size() - 1));
    out << line;
  }
  unsigned drops = 0;
  for (const auto& kv : s.stages) drops += kv.second.dropped;
  out << "drops: " << (drops ? "" : "none") << "\n";
  for (const auto& kv : s.stages) {
    if (!kv.second.dropped) continue;
    // Causes, most frequent first.
    std::vector<std::pair<unsigned, std::string>> causes;
    for (const auto& r : kv.second.drop_reasons) causes.emplace_back(r.second, r.first);
    std::sort(causes.begin(), causes.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string list;
    for (const auto& c : causes) list += (list.empty() ? "" : ", ") + c.second + " " + std::to_string(c.first);
    std::snprintf(line, sizeof(line), "  %-14s %4u  %s\n", kv.first.c_str(), kv.second.dropped, list.c_str());
    out << line;
  }
  out << formatStageTable(s);
  if (!s.table_file.empty()) out << "table: " << s.table_file << "\n";
  out << "video: " << (s.video.empty() ? "(not given)" : s.video) << "\n";
  return out.str();
}

}  // namespace fiv
