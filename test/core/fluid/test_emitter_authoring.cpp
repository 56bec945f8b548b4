// The authoring session's policy (fluid/emitter_authoring.h): toggling, moving and turning an
// emitter, the domain clamp and what counts as no change.
#include "fluid_in_video/fluid/emitter_authoring.h"

#include <gtest/gtest.h>

#include <limits>

namespace {

using fiv::fluid::Emitter;
using fiv::fluid::EmitterAuthoring;
using Change = EmitterAuthoring::Change;

Emitter emitterAt(const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  Emitter e;
  e.position = p;
  e.direction = d;
  return e;
}

TEST(EmitterAuthoring, DirectionsUnitAndEmittersOn) {
  const EmitterAuthoring a({emitterAt({0.25, 0, 1}, {0, 0, -2})});
  ASSERT_EQ(a.items().size(), 1u);
  EXPECT_TRUE(a.items()[0].enabled);
  EXPECT_NEAR((a.items()[0].emitter.direction - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
}

TEST(EmitterAuthoring, ToggleFlipsOneEmitter) {
  EmitterAuthoring a({emitterAt({0, 0, 1}, {0, 0, -1}), emitterAt({1, 0, 1}, {0, 0, -1})});
  EXPECT_FALSE(a.toggle(1));
  EXPECT_TRUE(a.items()[0].enabled);
  EXPECT_FALSE(a.items()[1].enabled);
  EXPECT_TRUE(a.toggle(1));
}

TEST(EmitterAuthoring, MoveTurnsClampsAndIgnoresNoChange) {
  EmitterAuthoring a({emitterAt({0, 0, 1}, {0, 0, -1})});
  std::string why;
  EXPECT_EQ(a.move(0, {0, 0, 1}, {0, 0, -3}, &why), Change::kNone);  // the same pose
  EXPECT_EQ(a.move(0, {0.5, 0, 1}, {1, 0, 0}, &why), Change::kMoved);
  EXPECT_NEAR((a.items()[0].emitter.position - Eigen::Vector3d(0.5, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.items()[0].emitter.direction - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);
  a.setDomain({-1, -1, 0}, {1, 1, 1});
  EXPECT_EQ(a.move(0, {0.6, 0, 1.7}, {1, 0, 0}, &why), Change::kClamped);
  EXPECT_NEAR((a.items()[0].emitter.position - Eigen::Vector3d(0.6, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(a.move(0, {0.6, 0, 5.0}, {1, 0, 0}, &why), Change::kNone);  // clamped onto where it is
  EXPECT_TRUE(why.empty());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(a.move(0, {nan, 0, 1}, {1, 0, 0}, &why), Change::kNone);
  EXPECT_FALSE(why.empty());
  why.clear();
  EXPECT_EQ(a.move(0, {0, 0, 1}, {0, 0, 0}, &why), Change::kNone);
  EXPECT_FALSE(why.empty());
  EXPECT_NEAR((a.items()[0].emitter.position - Eigen::Vector3d(0.6, 0, 1)).norm(), 0.0, 1e-12);
}

}  // namespace
