#include "fluid_in_video/synthetic/scene.h"
#include "fluid_in_video/synthetic/self_check.h"

#include <gtest/gtest.h>

using fiv::synthetic::SceneParams;
using fiv::synthetic::SceneRenderer;

TEST(SyntheticScene, ParamsValidate) {
  SceneParams p;
  EXPECT_EQ(p.validate(), "");
  p.scene = "nope";
  EXPECT_NE(p.validate(), "");
}
