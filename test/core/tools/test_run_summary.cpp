// The end-of-run summary of fiv_stats_summary: counts, drop causes, frames with fluid.
#include "run_summary.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace {

TEST(RunSummary, CountsFramesAndGroupsDropsByCause) {
  fiv::RunSummary s;
  // The player: 3 acked, then one ack timeout, then one incomplete frame skipped.
  s.addStats("player", 1, 0, 900.0, false, "");
  s.addStats("player", 2, 0, 1100.0, false, "");
  s.addStats("player", 3, 0, 1000.0, false, "");
  s.addStats("player", 3, 1, 0.0, true, "ack timeout");
  s.addStats("player", 3, 2, 0.0, true, "incomplete frame in the bag");
  // Completion: two background frames without an object, one unspecified drop.
  s.addStats("completion", 0, 1, 0.0, true, "no object");
  s.addStats("completion", 0, 2, 0.0, true, "no object");
  s.addStats("completion", 0, 3, 0.0, true, "");
  s.addStats("completion", 2, 3, 500.0, false, "");
  s.fluid_grids = 5;
  s.fluid_frames = 2;
  s.written = 3;
  s.wall_s = 10.0;
  s.video = "/abs/out/composite.mp4";
  EXPECT_EQ(s.frames(), 5u);  // the player's: acked + given up
  EXPECT_EQ(s.stages["completion"].drop_reasons["no object"], 2u);
  EXPECT_EQ(s.stages["completion"].drop_reasons["unspecified"], 1u);
  EXPECT_DOUBLE_EQ(s.stages["player"].max_ms, 1100.0);
  const std::string text = fiv::formatRunSummary(s);
  EXPECT_NE(text.find("frames: 5 in 10.0 s (0.50 frames/s), 3 written to the video"), std::string::npos) << text;
  EXPECT_NE(text.find("frames with fluid: 2 of 5"), std::string::npos) << text;
  // Most frequent cause first.
  EXPECT_NE(text.find("no object 2, unspecified 1"), std::string::npos) << text;
  EXPECT_NE(text.find("ack timeout 1"), std::string::npos) << text;
  EXPECT_NE(text.find("| player | 3 | 2 | 1000.0 | 1100.0 |"), std::string::npos) << text;
  EXPECT_NE(text.find("video: /abs/out/composite.mp4"), std::string::npos) << text;
  // One screen: well under 40 lines for a run of every stage.
  EXPECT_LT(std::count(text.begin(), text.end(), '\n'), 40);
}

TEST(RunSummary, NoDropsNoFluid) {
  fiv::RunSummary s;
  s.addStats("stereo", 4, 0, 70.0, false, "");
  const std::string text = fiv::formatRunSummary(s);
  EXPECT_EQ(s.frames(), 4u);  // no player: the largest stage count
  EXPECT_NE(text.find("drops: none"), std::string::npos) << text;
  EXPECT_NE(text.find("frames with fluid: none"), std::string::npos) << text;
}

// The fluid's simulated time per wall time: the stamp gaps between its states, each at most the
// fluid's max_frame_sim_time, over the wall time between the first and the last state.
TEST(RunSummary, FluidSimulatedTimePerWallTime) {
  fiv::RunSummary s;
  s.addStats("fluid", 4, 0, 100.0, false, "");
  // Stamps 10.0, 10.4, 11.4 (a gap over the cap of 0.5), 11.6, arriving over 3 s of wall time (out of order).
  s.fluid_states = {{10.0, 1.0}, {11.4, 3.0}, {10.4, 2.0}, {11.6, 4.0}};
  s.max_frame_sim_time = 0.5;
  double sim = 0, wall = 0;
  s.fluidPace(&sim, &wall);
  EXPECT_NEAR(sim, 0.4 + 0.5 + 0.2, 1e-9);
  EXPECT_NEAR(wall, 3.0, 1e-9);
  const std::string text = fiv::formatRunSummary(s);
  EXPECT_NE(text.find("fluid simulated: 1.1 s in 3.0 s of wall time (0.37 simulated s per wall s), 4 states with fluid, "
                      "one every 1.00 s"),
            std::string::npos)
      << text;
  s.max_frame_sim_time = 0.0;  // no cap: the whole stamp span
  s.fluidPace(&sim, &wall);
  EXPECT_NEAR(sim, 1.6, 1e-9);
  s.fluid_states.resize(1);  // one state: no pace, no line
  s.fluidPace(&sim, &wall);
  EXPECT_EQ(sim, 0.0);
  EXPECT_EQ(fiv::formatRunSummary(s).find("fluid simulated"), std::string::npos);
}

TEST(GridHoldsFluid, LevelSetAndDensity) {
  EXPECT_TRUE(fiv::gridHoldsFluid("level_set", {0.1f, 0.05f, -0.01f}));
  EXPECT_FALSE(fiv::gridHoldsFluid("level_set", {0.1f, 0.0f, 0.2f}));  // the surface touched, nothing inside
  EXPECT_TRUE(fiv::gridHoldsFluid("density", {0.f, 0.f, 0.3f}));
  EXPECT_FALSE(fiv::gridHoldsFluid("density", {0.f, 1e-9f, 0.f}));
  EXPECT_FALSE(fiv::gridHoldsFluid("density", {}));
}

}  // namespace
