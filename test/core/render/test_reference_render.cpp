// The compositor against the exact reference render on one synthetic scene (walker, a pool round
// its feet and a ball of water, the scene depth from our graph-cut stereo): issue 18's bounds on
// the liquid's pixels (mean abs error <= 6 grey levels, SSIM >= 0.85) and not one changed pixel
// where the object stands in front of the liquid. Plus the reference renderer's own exact cases.
#include "reference_case.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using fiv::render_tools::ReferenceCase;

TEST(ReferenceRender, NoLiquidIsTheNoiseFreeFrame) {
  fiv::synthetic::SceneParams sp;
  sp.frames = 2;
  const fiv::synthetic::SceneRenderer ren(sp);
  const fiv::synthetic::Frame f = ren.render(sp.background_frames, false);
  fiv::synthetic::ReferenceRender ref;
  std::string err;
  ASSERT_TRUE(fiv::synthetic::renderReference(ren, f, fiv::Mesh(), fiv::synthetic::ReferenceRenderParams(), &ref, &err)) << err;
  cv::Mat d;
  cv::absdiff(ref.rgb, f.left_rgb, d);
  double worst = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, 1.0);  // the same rays and shading, rounded once
  EXPECT_EQ(cv::countNonZero(ref.fluid_mask), 0);
  // An open mesh is refused.
  fiv::Mesh open = fiv::makeBox({-0.1f, -0.1f, 2.f}, {0.1f, 0.1f, 2.2f});
  open.triangles.pop_back();
  EXPECT_FALSE(fiv::synthetic::renderReference(ren, f, open, fiv::synthetic::ReferenceRenderParams(), &ref, &err));
}

// two_objects, the scene whose floor's stereo depth limited the score (0.838 before the
// background's planes), with the scene depth as the compositor stage makes it.
TEST(ReferenceRender, CompositorMatchesTheReferenceOnTwoObjects) {
  std::string err;
  auto compositor = fiv::render::Compositor::create(&err);
  ASSERT_NE(compositor, nullptr) << err;
  ReferenceCase c;
  ASSERT_TRUE(fiv::render_tools::runReferenceCase("two_objects", 15, compositor.get(), &c, &err,
                                                  fiv::render_tools::SceneDepthSource::kStereoPlanar))
      << err;
  ASSERT_GT(c.bias.fluid_pixels, 5000) << "the liquid must fill a good part of the view";
  ASSERT_GT(c.bias.occluded_pixels, 200) << "the objects must stand in front of some liquid";
  EXPECT_LE(c.bias.mae, 6.0);
  EXPECT_GE(c.bias.ssim, 0.85);
  EXPECT_EQ(c.bias.occluded_changed, 0);
  std::printf("two_objects frame %d: %d liquid pixels, MAE %.2f / %.2f, SSIM %.3f / %.3f (bias on / off), %d occluded, "
              "%d / %d changed there; background: %d planes, %d px on them\n",
              c.frame, c.bias.fluid_pixels, c.bias.mae, c.nobias.mae, c.bias.ssim, c.nobias.ssim, c.bias.occluded_pixels,
              c.bias.occluded_changed, c.nobias.occluded_changed, c.background_planes, c.background_on_planes);
}

}  // namespace
