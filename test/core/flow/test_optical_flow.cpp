// Back ends on an exactly known sub-pixel translation, forward-backward confidence, and the
// foreground restriction at the boundary of an object moving against a moving background.
#include "fluid_in_video/flow/extrapolate_flow.h"
#include "fluid_in_video/flow/fill_inconsistent_flow.h"
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/optical_flow.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

using namespace fiv::flow;

namespace {

// Smooth random texture (band-limited noise), CV_8UC1, deterministic.
cv::Mat texture(int w, int h, unsigned seed, double blur = 1.5) {
  cv::RNG rng(seed);
  cv::Mat n(h, w, CV_32FC1);
  rng.fill(n, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(n, n, cv::Size(0, 0), blur);
  cv::normalize(n, n, 10, 245, cv::NORM_MINMAX);
  cv::Mat out;
  n.convertTo(out, CV_8UC1);
  return out;
}

// image(x - d) sampled bilinearly (so the flow from `img` to the result is +d everywhere).
cv::Mat shift(const cv::Mat& img, double dx, double dy) {
  cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(img, out, m, img.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

cv::Mat interior(const cv::Size& s, int margin) {
  cv::Mat m(s, CV_8UC1, cv::Scalar(0));
  m(cv::Rect(margin, margin, s.width - 2 * margin, s.height - 2 * margin)).setTo(255);
  return m;
}

}  // namespace

TEST(OpticalFlow, ParamsValidate) {
  FlowParams p;
  EXPECT_EQ(p.validate(), "");
  p.method = "nope";
  EXPECT_NE(p.validate(), "");
  p = FlowParams();
  p.mask_mode = "x";
  EXPECT_NE(p.validate(), "");
  p = FlowParams();
  p.fb_sigma = 0;
  EXPECT_NE(p.validate(), "");
}

class BackEnd : public ::testing::TestWithParam<std::string> {};

// Every back end recovers a uniform sub-pixel translation (1.6, -0.8) px on a 160x120 texture.
TEST_P(BackEnd, RecoversSubpixelTranslation) {
  const cv::Mat a = texture(160, 120, 7);
  const cv::Mat b = shift(a, 1.6, -0.8);
  FlowParams p;
  p.method = GetParam();
  p.mask_mode = "none";
  const FlowResult r = computeFlow(a, b, cv::Mat(), cv::Mat(), p);
  const cv::Mat truth(a.size(), CV_32FC2, cv::Scalar(1.6, -0.8));
  const FlowError e = evaluateFlow(r.flow, truth, interior(a.size(), 12));
  // Farneback (polynomial expansion) is the least accurate back end: its bound is looser.
  const double bound = p.method == "farneback" ? 0.1 : (p.method == "dis_ultrafast" || p.method == "dis_fast") ? 0.15 : 0.08;
  std::printf("%s: EPE %.4f px, mean interior confidence %.3f\n", p.method.c_str(), e.epe,
              cv::mean(r.confidence, interior(a.size(), 12))[0]);
  EXPECT_LT(e.epe, bound) << p.method;
  // Forward-backward consistency: a consistent flow gets a high confidence in the interior.
  EXPECT_GT(cv::mean(r.confidence, interior(a.size(), 12))[0], 0.6) << p.method;
}

INSTANTIATE_TEST_SUITE_P(All, BackEnd, ::testing::Values("dis_ultrafast", "dis_fast", "dis_medium", "dis_fine",
                                                         "dis_vr", "dis", "sparse_to_dense", "rlof", "deepflow", "tvl1",
                                                         "farneback"));

// Texture with structure at several scales (2, 6 and 16 px), as real images have.
cv::Mat multiscaleTexture(int w, int h, unsigned seed) {
  cv::Mat sum(h, w, CV_32FC1, cv::Scalar(0));
  for (double blur : {2.0, 6.0, 16.0}) {
    cv::Mat t;
    texture(w, h, seed++, blur).convertTo(t, CV_32FC1);
    sum += t;
  }
  cv::normalize(sum, sum, 10, 245, cv::NORM_MINMAX);
  cv::Mat out;
  sum.convertTo(out, CV_8UC1);
  return out;
}

// A large motion: a 120x90 textured patch moving (27, -11) px over a static texture (320x240),
// textured at several scales: the default back end finds it.
TEST(OpticalFlow, LargeMotionOfAPatch) {
  const cv::Mat bg = multiscaleTexture(320, 240, 3), fg = multiscaleTexture(320, 240, 15);
  const cv::Rect at(80, 80, 120, 90), moved(80 + 27, 80 - 11, 120, 90);
  cv::Mat a = bg.clone(), b = bg.clone();
  fg(at).copyTo(a(at));
  fg(at).copyTo(b(moved));
  cv::Mat truth(a.size(), CV_32FC2, cv::Scalar(1e10, 1e10));
  truth(cv::Rect(at.x + 10, at.y + 10, at.width - 20, at.height - 20)).setTo(cv::Scalar(27, -11));  // the patch's interior
  FlowParams p;
  const double e = evaluateFlow(computeRawFlow(a, b, p), truth).epe;
  std::printf("27 x -11 px patch: EPE %.3f px (default %s)\n", e, p.method.c_str());
  EXPECT_LT(e, 0.3);
  p.method = "dis";
  p.dis_patch_stride = p.dis_patch_size + 1;  // longer than the patch
  EXPECT_FALSE(p.validate().empty());
}

// Largest difference between a CV_32FC2 image and a constant vector.
double maxDiff(const cv::Mat& flow, cv::Vec2f v) {
  double d = 0;
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) d = std::max(d, cv::norm(flow.at<cv::Vec2f>(y, x) - v, cv::NORM_INF));
  return d;
}

// A uniform motion is predicted unchanged, forward and backward (the reverse of a flow,
// extrapolateFlow(-f, -1), too). A block moving (5, 2) px on a still field: where it lands the
// its flow lands 5 px right, 2 down; where the still pixels beside it land too, the mean (2.5, 1);
// the place it left, where nothing lands, keeps its flow.
TEST(OpticalFlow, ExtrapolateFlowMovesTheMotion) {
  const cv::Mat uniform(40, 80, CV_32FC2, cv::Scalar(5, 2));
  EXPECT_LT(maxDiff(extrapolateFlow(uniform, 1), {5, 2}), 1e-5);
  EXPECT_LT(maxDiff(extrapolateFlow(cv::Mat(-uniform), -1), {-5, -2}), 1e-5);
  const cv::Mat half(40, 80, CV_32FC2, cv::Scalar(0.5, -0.25));  // sub-pixel: bilinear weights, normalised
  EXPECT_LT(maxDiff(extrapolateFlow(half, 1), {0.5, -0.25}), 1e-5);
  const cv::Rect block(20, 10, 20, 10);
  cv::Mat fwd(40, 80, CV_32FC2, cv::Scalar(0, 0));
  fwd(block).setTo(cv::Scalar(5, 2));
  const cv::Mat next = extrapolateFlow(fwd, 1);
  EXPECT_LT(maxDiff(next(cv::Rect(26, 13, 13, 6)), {5, 2}), 1e-6);  // the block's pixels only
  EXPECT_LT(maxDiff(next(cv::Rect(41, 13, 3, 6)), {2.5, 1}), 1e-6);  // the block's and the still ones
  EXPECT_LT(maxDiff(next(cv::Rect(20, 10, 4, 1)), {5, 2}), 1e-6);     // left behind, nothing lands
  EXPECT_LT(maxDiff(next(cv::Rect(60, 0, 20, 40)), {0, 0}), 1e-6);
  cv::Mat bwd(40, 80, CV_32FC2, cv::Scalar(0, 0));
  bwd(block).setTo(cv::Scalar(-5, -2));  // the same motion as a backward flow: lands at x + 5
  const cv::Mat prev = extrapolateFlow(bwd, -1);
  EXPECT_LT(maxDiff(prev(cv::Rect(26, 13, 13, 6)), {-5, -2}), 1e-6);
  EXPECT_LT(maxDiff(prev(cv::Rect(41, 13, 3, 6)), {-2.5, -1}), 1e-6);
  EXPECT_THROW(extrapolateFlow(cv::Mat(4, 4, CV_32FC1), 1), std::invalid_argument);
  EXPECT_THROW(extrapolateFlow(fwd, 0), std::invalid_argument);
}

// A 20 px wide textured bar moving 36 px per frame over a still texture, segmented (fill mode,
// as the scene-flow stage runs): lost from scratch (the pyramid blurs it away before its motion
// is small); found from the previous pair's flow predicted at constant velocity, that pair run
// from its true flow (a sequence on track). The initial flow is only tried: zero changes nothing.
TEST(OpticalFlow, InitialFlowFindsANarrowFastBar) {
  const cv::Mat bg = multiscaleTexture(320, 240, 5), fg = multiscaleTexture(320, 240, 21);
  const int width = 20, step = 36;
  auto bar = [&](int t) { return cv::Rect(40 + step * t, 40, width, 150); };
  auto frame = [&](int t) {
    cv::Mat img = bg.clone();
    fg(bar(0)).copyTo(img(bar(t)));  // the bar carries its texture
    return img;
  };
  auto mask = [&](int t) {
    cv::Mat m(240, 320, CV_8UC1, cv::Scalar(0));
    m(bar(t)).setTo(255);
    return m;
  };
  cv::Mat flow1(240, 320, CV_32FC2, cv::Scalar(0, 0));
  flow1(bar(1)).setTo(cv::Scalar(step, 0));
  cv::Mat truth(240, 320, CV_32FC2, cv::Scalar(1e10, 1e10));
  truth(cv::Rect(bar(2).x, 45, width, 140)).setTo(cv::Scalar(step, 0));  // the bar at t = 2, its ends left out
  FlowParams p;
  p.forward_backward = false;
  const cv::Mat previous = computeFlow(frame(1), frame(2), mask(1), mask(2), p, flow1).flow;
  const cv::Mat a = frame(2), b = frame(3), ma = mask(2), mb = mask(3);
  const double scratch = evaluateFlow(computeFlow(a, b, ma, mb, p).flow, truth).epe;
  const double prior = evaluateFlow(computeFlow(a, b, ma, mb, p, extrapolateFlow(previous, 1)).flow, truth).epe;
  const double zero = evaluateFlow(computeFlow(a, b, ma, mb, p, cv::Mat(240, 320, CV_32FC2, cv::Scalar(0, 0))).flow, truth).epe;
  std::printf("20 px bar, 36 px: EPE from scratch %.2f px, from the predicted flow %.2f px, from zero %.2f px\n", scratch,
              prior, zero);
  EXPECT_GT(scratch, 20.0);
  EXPECT_LT(prior, 1.5);
  EXPECT_DOUBLE_EQ(zero, scratch);
  EXPECT_THROW(computeFlow(a, b, ma, mb, p, cv::Mat(10, 10, CV_32FC2)), std::invalid_argument);
  p.method = "farneback";
  EXPECT_THROW(computeRawFlow(a, b, p, flow1), std::invalid_argument);
}

// An affine flow over a textured disc with a lost blob inside (a wrong flow, forward-backward
// inconsistent): the fill brings the blob back to the affine motion from the consistent pixels
// around it and changes nothing else; too few consistent pixels, and it changes nothing.
TEST(OpticalFlow, FillInconsistentFlowFromItsNeighbours) {
  const cv::Mat img = texture(160, 120, 11);
  cv::Mat disc(120, 160, CV_8UC1, cv::Scalar(0));
  cv::circle(disc, {80, 60}, 45, cv::Scalar(255), -1);
  cv::Mat truth(120, 160, CV_32FC2);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) truth.at<cv::Vec2f>(y, x) = cv::Vec2f(3.f + 0.02f * x, -1.f + 0.01f * y);
  cv::Mat lost(120, 160, CV_8UC1, cv::Scalar(0));
  cv::circle(lost, {90, 55}, 12, cv::Scalar(255), -1);
  lost.at<uchar>(5, 5) = 255;  // a lost pixel outside the disc stays lost
  cv::Mat flow = truth.clone(), err(120, 160, CV_32FC1, cv::Scalar(0.1));
  flow.setTo(cv::Scalar(20, 20), lost);
  err.setTo(cv::Scalar(5), lost);
  // The worst filled pixel's distance to the affine flow, and the largest change elsewhere.
  auto check = [&](const cv::Mat& filled, double* worst, double* changed_elsewhere) {
    *worst = *changed_elsewhere = 0;
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x) {
        const cv::Vec2f f = filled.at<cv::Vec2f>(y, x);
        if (lost.at<uchar>(y, x) && disc.at<uchar>(y, x))
          *worst = std::max(*worst, cv::norm(f - truth.at<cv::Vec2f>(y, x)));
        else
          *changed_elsewhere = std::max(*changed_elsewhere, cv::norm(f - flow.at<cv::Vec2f>(y, x)));
      }
  };
  double worst = 0, changed_elsewhere = 0;
  check(fillInconsistentFlow(flow, err, img, disc, 1.5, 0.3), &worst, &changed_elsewhere);
  std::printf("fill: worst filled pixel %.3f px from the affine flow\n", worst);
  EXPECT_LT(worst, 0.3);
  EXPECT_EQ(changed_elsewhere, 0.0);
  const double lost_share = cv::countNonZero(lost & disc) / static_cast<double>(cv::countNonZero(disc));
  const cv::Mat kept = fillInconsistentFlow(flow, err, img, disc, 1.5, 1.0 - 0.5 * lost_share);
  EXPECT_EQ(cv::norm(kept, flow, cv::NORM_INF), 0.0);
  EXPECT_THROW(fillInconsistentFlow(flow, cv::Mat(10, 10, CV_32FC1), img, disc, 1.5, 0.3), std::invalid_argument);
  // The interpolation at half resolution: the same blob within a bound, nothing else changed.
  double worst_half = 0, changed_half = 0;
  check(fillInconsistentFlow(flow, err, img, disc, 1.5, 0.3, 0.5), &worst_half, &changed_half);
  std::printf("fill at half resolution: worst filled pixel %.3f px from the affine flow\n", worst_half);
  EXPECT_LT(worst_half, 0.3);
  EXPECT_EQ(changed_half, 0.0);
  EXPECT_THROW(fillInconsistentFlow(flow, err, img, disc, 1.5, 0.3, 0.0), std::invalid_argument);
}

// The fill changes the flow only where it was inconsistent, and not the confidence.
TEST(OpticalFlow, FillKeepsTheConfidenceAndTheConsistentFlow) {
  const cv::Mat bg = multiscaleTexture(320, 240, 5), fg = multiscaleTexture(320, 240, 21);
  auto frame = [&](int dx) {
    cv::Mat img = bg.clone();
    fg(cv::Rect(60, 60, 40, 120)).copyTo(img(cv::Rect(60 + dx, 60, 40, 120)));
    return img;
  };
  cv::Mat m0(240, 320, CV_8UC1, cv::Scalar(0)), m1 = m0.clone();
  m0(cv::Rect(60, 60, 40, 120)).setTo(255);
  m1(cv::Rect(90, 60, 40, 120)).setTo(255);
  FlowParams p;
  const FlowResult plain = computeFlow(frame(0), frame(30), m0, m1, p);
  p.fb_fill = true;
  const FlowResult filled = computeFlow(frame(0), frame(30), m0, m1, p);
  EXPECT_EQ(cv::norm(plain.confidence, filled.confidence, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(plain.backward, filled.backward, cv::NORM_INF), 0.0);
  const cv::Mat consistent = forwardBackwardError(plain.flow, plain.backward) <= p.fb_max_error;
  double most = 0;
  int changed = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const double d = cv::norm(plain.flow.at<cv::Vec2f>(y, x) - filled.flow.at<cv::Vec2f>(y, x));
      if (consistent.at<uchar>(y, x)) most = std::max(most, d);
      else changed += d > 0;
    }
  EXPECT_EQ(most, 0.0);
  EXPECT_GT(changed, 0);  // the bar's inconsistent pixels (where it uncovers the background) are filled
}

TEST(OpticalFlow, ForwardBackwardErrorExact) {
  cv::Mat f(20, 30, CV_32FC2, cv::Scalar(2, 1)), b(20, 30, CV_32FC2, cv::Scalar(-2, -1));
  cv::Mat e = forwardBackwardError(f, b);
  EXPECT_NEAR(e.at<float>(5, 5), 0.f, 1e-6);
  EXPECT_TRUE(std::isinf(e.at<float>(19, 29)));  // lands outside
  b.setTo(cv::Scalar(-1, -1));
  e = forwardBackwardError(f, b);
  EXPECT_NEAR(e.at<float>(5, 5), 1.f, 1e-6);
  const cv::Mat c = confidenceFromError(e, 1.0, 0.5);
  EXPECT_EQ(c.at<float>(5, 5), 0.f);  // beyond max_error
  const cv::Mat c2 = confidenceFromError(e, 1.0, 2.0);
  EXPECT_NEAR(c2.at<float>(5, 5), std::exp(-0.5), 1e-6);
}

// A textured disc moving (+2.5, +1) px over a background texture moving (-2, 0) px. Near the
// disc's boundary (inside, within 3 px) the foreground-restricted flow ("fill") must be more
// accurate than the full-frame flow, and the empty-mask case gives zero confidence.
TEST(OpticalFlow, ForegroundRestrictionSharpensBoundary) {
  const int w = 200, h = 150;
  const cv::Mat bg = texture(w + 40, h + 40, 3, 2.0), fgtex = texture(w + 40, h + 40, 11, 1.2);
  auto render = [&](double t, cv::Mat* img, cv::Mat* mask) {
    cv::Mat bgs = shift(bg, -2.0 * t, 0)(cv::Rect(20, 20, w, h)).clone();
    cv::Mat fgs = shift(fgtex, 2.5 * t, 1.0 * t)(cv::Rect(20, 20, w, h)).clone();
    *mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
    cv::circle(*mask, cv::Point2d(90 + 2.5 * t, 75 + 1.0 * t), 40, cv::Scalar(255), cv::FILLED, cv::LINE_8);
    *img = bgs.clone();
    fgs.copyTo(*img, *mask);
  };
  cv::Mat i0, i1, m0, m1;
  render(0, &i0, &m0);
  render(1, &i1, &m1);
  cv::Mat truth(h, w, CV_32FC2, cv::Scalar(-2.0, 0));
  truth.setTo(cv::Scalar(2.5, 1.0), m0);
  cv::Mat inner;
  cv::erode(m0, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
  const cv::Mat band = m0 & ~inner;  // foreground pixels within 3 px of the boundary
  ASSERT_GT(cv::countNonZero(band), 500);
  FlowParams p;
  p.forward_backward = false;
  p.mask_mode = "none";
  const FlowError full = evaluateFlow(computeFlow(i0, i1, m0, m1, p).flow, truth, band);
  p.mask_mode = "fill";
  const FlowError fill = evaluateFlow(computeFlow(i0, i1, m0, m1, p).flow, truth, band);
  std::printf("boundary band EPE: full-frame %.3f px, fill %.3f px\n", full.epe, fill.epe);
  EXPECT_LT(fill.epe, 0.7 * full.epe) << "fill " << fill.epe << " vs full-frame " << full.epe;
  EXPECT_LT(fill.epe, 0.35);

  const cv::Mat none(h, w, CV_8UC1, cv::Scalar(0));
  p.forward_backward = true;
  const FlowResult e = computeFlow(i0, i1, none, none, p);
  EXPECT_EQ(cv::countNonZero(e.confidence), 0);
  EXPECT_EQ(cv::norm(e.flow, cv::NORM_INF), 0.0);
}
