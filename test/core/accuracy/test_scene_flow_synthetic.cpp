// Partial scene flow against the synthetic ground truth (fiv::synthetic::SceneRenderer): the
// median 3D velocity error of measured visible vertices is at most 10 % of the peak object
// speed (issue 4), most visible vertices are measured, and the foreground-restricted flow
// beats the full-frame flow near object boundaries.
#include "../../../src/tools/eval_flow/synthetic_flow_eval.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace fiv::flow;

namespace {

void report(const char* name, const SyntheticEvalResult& r) {
  std::printf("%s: %d frames, peak %.3f m/s; forward median %.4f m/s (%.1f %%), measured %.1f %%; backward median "
              "%.4f m/s (%.1f %%), measured %.1f %%\n",
              name, r.frames, r.peak_speed, r.forward.median_error, 100 * r.forward.median_error / r.peak_speed,
              100 * r.forward.measured_fraction, r.backward.median_error, 100 * r.backward.median_error / r.peak_speed,
              100 * r.backward.measured_fraction);
  for (const auto& [mode, e] : r.boundary_epe)
    std::printf("  boundary EPE %s: %.3f px (interior %.3f px)\n", mode.c_str(), e, r.interior_epe.at(mode));
}

}  // namespace

TEST(SceneFlowSynthetic, WalkerVelocityErrorAndBoundary) {
  SyntheticEvalOptions o;
  o.scene.scene = "walker";
  o.scene.frames = 8;
  o.frame_step = 3;
  o.mask_modes = {"none", "fill"};
  const SyntheticEvalResult r = evaluateSyntheticSceneFlow(o);
  report("walker", r);
  ASSERT_GE(r.frames, 2);
  ASSERT_GT(r.peak_speed, 0.1);
  // Measured here: 2.2 % (forward) / 2.0 % (backward), 35.4 / 34.6 % of the vertices measured
  // (the 17x17 depth window of the default discontinuity_radius 8 leaves the walker's thin limbs
  // and the silhouette's band unmeasured; 80 % with radius 2).
  EXPECT_LE(r.forward.median_error, 0.10 * r.peak_speed);
  EXPECT_LE(r.backward.median_error, 0.10 * r.peak_speed);
  EXPECT_LE(r.backward.median_error, 0.05 * r.peak_speed);
  EXPECT_GT(r.forward.measured_fraction, 0.3);
  EXPECT_GT(r.backward.measured_fraction, 0.3);
  // Foreground restriction sharpens boundaries (measured 0.186 vs 0.237 px).
  EXPECT_LT(r.boundary_epe.at("fill"), r.boundary_epe.at("none"));
}

// Object frames 0, 8, 16: at 16 the ball passes in front of the crate. Crate vertices that land
// on the ball at t+1 read its depth: 10.2 m/s off with max_speed 20, 0.61 m/s with the default
// (the worst vertex); the completion then spread them and the liquid was thrown around
// (docs/flow.md).
TEST(SceneFlowSynthetic, TwoObjectsVelocityError) {
  SyntheticEvalOptions o;
  o.scene.scene = "two_objects";
  o.scene.frames = 24;
  o.frame_step = 8;
  o.mask_modes = {"fill"};
  const SyntheticEvalResult r = evaluateSyntheticSceneFlow(o);
  report("two_objects", r);
  std::printf("two_objects: worst vertex error forward %.2f m/s, backward %.2f m/s\n", r.forward.max_error,
              r.backward.max_error);
  ASSERT_GE(r.frames, 3);
  EXPECT_LE(r.backward.median_error, 0.10 * r.peak_speed);
  EXPECT_LE(r.forward.median_error, 0.10 * r.peak_speed);
  EXPECT_GT(r.backward.measured_fraction, 0.5);
  EXPECT_LE(r.forward.max_error, r.peak_speed);
  EXPECT_LE(r.backward.max_error, r.peak_speed);
}

// Large motions (issue 15): the walker and two_objects sped up so that the 99th percentile of
// the objects' flow is ~30 px, flow as the pipeline computes it (ground-truth masks, fill; the
// temporal prior from the pair's three earlier frames, run first as the stage runs a sequence).
// The choice of fiv_select_flow (the default's DIS with the prior, docs/flow.md) beats the
// previous default dis_fine on both, and its prior is what brings the walker (arms moving 3-4
// times their width) from 5.7 px to 1.7.
TEST(FlowLargeMotion, DefaultBeatsDisFineAtThirtyPixels) {
  FlowParams fine, scratch, prior;
  fine.method = "dis_fine";
  fine.temporal_prior = false;  // the previous default as it was
  prior.temporal_prior = true;  // the choice of fiv_select_flow (the default)
  scratch.temporal_prior = false;  // the same back end without it
  double sum = 0, sum_scratch = 0;
  for (const char* scene : {"walker", "two_objects"}) {
    const LargeMotionPair pair = largeMotionPair(scene, 30.0);
    const double e = largeMotionEpe(pair, prior), n = largeMotionEpe(pair, scratch), f = largeMotionEpe(pair, fine);
    std::printf("%s: object flow p99 %.1f px; EPE with the prior %.3f px, without %.3f px, dis_fine %.3f px\n",
                pair.name.c_str(), pair.p99, e, n, f);
    EXPECT_GT(pair.p99, 24.0);
    EXPECT_LT(e, f) << scene;
    sum += e;
    sum_scratch += n;
  }
  // Measured 1.69 (walker) and 0.79 px (two_objects), mean 1.24 px (without the prior 5.71 and
  // 0.79 px, mean 3.25 px); 20 % margin.
  EXPECT_LT(sum / 2, 1.5);
  EXPECT_LT(sum, 0.6 * sum_scratch);
}
