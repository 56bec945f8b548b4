// The live pace (live_pace.h, fluid_stage.h): the cell scale chosen from a measured cost per
// simulated second, and the stage restarting on the coarser grid in a live run. No timing is
// asserted: the stage's tests use targets that any or no measured cost meets.
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/fluid_stage.h"
#include "fluid_in_video/fluid/live_pace.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

using namespace fiv;
using namespace fiv::fluid;

namespace {

LivePaceParams pace(double target, int max_scale, double exponent) {
  LivePaceParams p;
  p.target = target;
  p.max_cell_scale = max_scale;
  p.cost_exponent = exponent;
  return p;
}

// 15 x 16 x 16 cells of 5 cm: twice as wide, the grid is 8 cells (0.8 m) along x; the pool fills
// the placed grid.
FluidStageParams tank(double target, int max_scale) {
  FluidStageParams p;
  p.fluid.domain_min = Eigen::Vector3d(0, 0, 0);
  p.fluid.domain_max = Eigen::Vector3d(0.75, 0.8, 0.8);
  p.fluid.voxel_size = 0.05;
  InitialVolume v;
  v.shape.min_corner = Eigen::Vector3d(0, 0, 0);
  v.shape.max_corner = Eigen::Vector3d(0.75, 0.8, 0.3);
  p.scene.volumes.push_back(v);
  p.live_pace.target = target;
  p.live_pace.max_cell_scale = max_scale;
  p.live_pace.window = 0.1;
  return p;
}

FluidInput frame(int k) {
  FluidInput in;
  in.stamp = 100.0 + k / 15.0;
  in.object = makeBox(Eigen::Vector3f(0.3f, 0.3f, 0.2f), Eigen::Vector3f(0.5f, 0.5f, 0.5f));
  in.object.velocities.assign(in.object.positions.size(), Eigen::Vector3f::Zero());
  in.want_surface = false;
  return in;
}

int countNotes(const FluidOutput& o, const std::string& text) {
  int n = 0;
  for (const StageNote& note : o.notes) n += note.text.find(text) != std::string::npos;
  return n;
}

}  // namespace

TEST(LivePace, ChoosesTheSmallestScaleThatMeetsTheTarget) {
  // 9 s per simulated s against 0.5: 18x cheaper needed; 2^3 = 8 is not enough, 3^3 = 27 is.
  EXPECT_EQ(chooseCellScale(9.0, 1, pace(0.5, 4, 3.0)), 3);
  // With the cost falling as scale^4, 2^4 = 16 < 18 still needs 3; 3.0 / 0.5 = 6 needs only 2.
  EXPECT_EQ(chooseCellScale(9.0, 1, pace(0.5, 4, 4.0)), 3);
  EXPECT_EQ(chooseCellScale(3.0, 1, pace(0.5, 4, 3.0)), 2);
  // From scale 2, a pace of 1.5 (3x over) needs (s / 2)^3 >= 3: s = 3 (3.375), not 4.
  EXPECT_EQ(chooseCellScale(1.5, 2, pace(0.5, 4, 3.0)), 3);
  // Exactly on the target is within it.
  EXPECT_EQ(chooseCellScale(4.0, 1, pace(0.5, 4, 3.0)), 2);
}

TEST(LivePace, StaysWithinItsBoundsAndNeverGoesFiner) {
  EXPECT_EQ(chooseCellScale(1000.0, 1, pace(0.5, 3, 3.0)), 3);  // no scale reaches it: the coarsest
  EXPECT_EQ(chooseCellScale(0.4, 1, pace(0.5, 3, 3.0)), 1);     // within the target
  EXPECT_EQ(chooseCellScale(0.01, 3, pace(0.5, 3, 3.0)), 3);    // never finer
  EXPECT_EQ(chooseCellScale(50.0, 3, pace(0.5, 3, 3.0)), 3);    // at the coarsest already
  EXPECT_EQ(chooseCellScale(50.0, 1, pace(0.0, 3, 3.0)), 1);    // off
  EXPECT_EQ(chooseCellScale(std::numeric_limits<double>::quiet_NaN(), 2, pace(0.5, 3, 3.0)), 2);
  EXPECT_EQ(chooseCellScale(-1.0, 1, pace(0.5, 3, 3.0)), 1);
  EXPECT_EQ(chooseCellScale(50.0, 1, pace(0.5, 1, 3.0)), 1);     // max 1: the placed grid only
  EXPECT_TRUE(pace(0.5, 3, 3.0).validate().empty());
  EXPECT_FALSE(pace(-1.0, 3, 3.0).validate().empty());
  EXPECT_FALSE(pace(0.5, 0, 3.0).validate().empty());
  EXPECT_FALSE(pace(0.5, 3, 0.0).validate().empty());
}

// A target no real step meets: after the first window the stage restarts on cells twice as wide
// (the most allowed), the same domain, said once; time starts again at the next mesh.
TEST(LivePace, StageRestartsOnTheCoarserGridOnce) {
  FluidStage stage(tank(1e-12, 2));
  ASSERT_TRUE(stage.ok()) << stage.error();
  const Eigen::Vector3i placed = stage.solver().grid().n;
  int said = 0, k = 0;
  FluidOutput o;
  for (; k < 12 && stage.cellScale() == 1; ++k) said += countNotes(o = stage.process(frame(k)), "the simulation restarts");
  ASSERT_EQ(stage.cellScale(), 2);
  EXPECT_EQ(said, 1);
  EXPECT_FALSE(o.dropped()) << o.reason;
  EXPECT_NEAR(o.sim_time, (k - 1) / 15.0, 1e-9);  // that frame's state, from the placed grid
  EXPECT_DOUBLE_EQ(stage.solver().params().voxel_size, 0.1);
  EXPECT_EQ(stage.solver().grid().n, Eigen::Vector3i(8, 8, 8));
  EXPECT_EQ(placed, Eigen::Vector3i(15, 16, 16));
  // The pool reaches the coarser grid's x+ wall too: its last cell (0.7..0.8 m) seeded whole, not to 0.75 m.
  double max_x = 0;
  for (const Eigen::Vector3d& q : stage.solver().particlePositions()) max_x = std::max(max_x, q.x());
  EXPECT_GT(max_x, 0.76);
  o = stage.process(frame(k++));
  EXPECT_DOUBLE_EQ(o.sim_time, 0.0);
  for (int i = 0; i < 6; ++i) said += countNotes(o = stage.process(frame(k++)), "the simulation restarts");
  EXPECT_EQ(said, 1);
  EXPECT_EQ(stage.cellScale(), 2);
  EXPECT_NEAR(o.sim_time, 6 / 15.0, 1e-9);
  EXPECT_FALSE(o.volume.data.empty());
}

// A target every step meets, and the live pace off: the placed grid, said at most once.
TEST(LivePace, StageKeepsThePlacedGridWithinTheTargetOrOff) {
  FluidStage within(tank(1e12, 3)), off(tank(0.0, 3));
  ASSERT_TRUE(within.ok() && off.ok());
  int kept = 0, off_notes = 0;
  for (int k = 0; k < 8; ++k) {
    kept += countNotes(within.process(frame(k)), "live pace");
    off_notes += countNotes(off.process(frame(k)), "live pace");
  }
  EXPECT_EQ(kept, 1);
  EXPECT_EQ(off_notes, 0);
  EXPECT_EQ(within.cellScale(), 1);
  EXPECT_EQ(off.cellScale(), 1);
  EXPECT_DOUBLE_EQ(within.solver().params().voxel_size, 0.05);
  EXPECT_EQ(within.solver().particleCount(), off.solver().particleCount());
}
