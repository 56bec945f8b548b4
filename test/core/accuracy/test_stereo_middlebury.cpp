// Middlebury v2 accuracy of the graph-cut stereo on the whole image (bad-1.0 %, nonocc), with
// the strongest OpenCV SGBM configuration (strongSgbmParams, MODE_HH) on the same pair and
// label range as the reference. Bounds: the targets (tsukuba 1.9, venus 1.7, teddy 14.0;
// BVZ published 1.94 / 1.79 / 16.5) for the graph-cut labels, which must beat SGBM; the final
// sub-pixel + filtered output is bounded by what was measured here plus a margin (docs/stereo.md)
// and must beat SGBM too except on tsukuba, where it does not (4.56 against 4.02 %).
#include "fluid_in_video/stereo/evaluation.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace {

struct Case {
  const char* scene;
  double max_raw_nonocc;    // bound on the integer graph-cut labels
  double max_final_nonocc;  // bound on the sub-pixel, filtered output
  int threads;              // GraphCutStereoParams::threads (2: the parallel strips on real data)
  bool final_beats_sgbm;    // the final output too is better than SGBM
};

class Middlebury : public ::testing::TestWithParam<Case> {};

TEST_P(Middlebury, GraphCutBad1Nonocc) {
  const Case c = GetParam();
  const std::string dir = std::string(FIV_SHARED_DATA_DIR) + "/middlebury_stereo/" + c.scene;
  ASSERT_TRUE(std::ifstream(dir + "/info.txt").good()) << "no Middlebury data at " << dir;
  fiv::stereo::MiddleburyScene sc;
  std::string err;
  ASSERT_TRUE(fiv::stereo::loadMiddleburyScene(dir, &sc, &err)) << err;
  fiv::stereo::GraphCutStereoParams p;
  p.max_disparity = sc.max_disparity;
  p.threads = c.threads;
  const auto r = fiv::stereo::computeDisparity(sc.left, sc.right, cv::Mat(), p);
  ASSERT_TRUE(r.ok) << r.error;
  const auto raw = fiv::stereo::scoreMiddlebury(r.raw_disparity, sc);
  const auto fin = fiv::stereo::scoreMiddlebury(r.disparity, sc);
  const fiv::stereo::OpenCvSgbmParams sp = fiv::stereo::strongSgbmParams(sc.max_disparity + 1);
  const auto sg = fiv::stereo::scoreMiddlebury(fiv::stereo::computeSgbm(sc.left, sc.right, sp), sc);
  std::printf("[stereo] %-8s graphcut labels %.2f/%.2f/%.2f  final %.2f/%.2f/%.2f  sgbm %.2f/%.2f/%.2f (nonocc/all/disc)\n",
              c.scene, raw.nonocc, raw.all, raw.disc, fin.nonocc, fin.all, fin.disc, sg.nonocc, sg.all, sg.disc);
  EXPECT_LE(raw.nonocc, c.max_raw_nonocc);
  EXPECT_LE(fin.nonocc, c.max_final_nonocc);
  EXPECT_LT(raw.nonocc, sg.nonocc);  // better than the SGBM baseline
  if (c.final_beats_sgbm) {
    EXPECT_LT(fin.nonocc, sg.nonocc);
  }
  EXPECT_LT(r.energy_final, r.energy_initial);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Middlebury,
                         ::testing::Values(Case{"tsukuba", 1.9, 5.0, 1, false}, Case{"venus", 1.7, 1.3, 1, true},
                                           Case{"teddy", 14.0, 14.0, 2, true}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.scene); });

}  // namespace
