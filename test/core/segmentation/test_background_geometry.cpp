// Exact small stereo cases for the geometric evidence and the shadow-aware segmentation: a
// textured background plane at disparity 6 px, a textured square at 14 px in front of it, a
// shadow and a gain change that keep the background's geometry.
#include "fluid_in_video/segmentation/background_geometry.h"
#include "fluid_in_video/segmentation/stereo_segmenter.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

namespace {

using namespace fiv::segmentation;

constexpr int kW = 96, kH = 72, kD = 6, kDsq = 14;
const cv::Rect kSquare(40, 20, 28, 26);   // in the left image
const cv::Rect kShadow(8, 44, 30, 20);    // a background region (left image coordinates)
const cv::Rect kFlat(60, 48, 34, 22);     // untextured background region

cv::Mat texture(int seed, int width) {
  cv::Mat t(kH, width, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(t, cv::RNG::UNIFORM, 30, 220);
  cv::GaussianBlur(t, t, cv::Size(3, 3), 0.8);
  return t;
}

cv::Mat addNoise(const cv::Mat& img, unsigned seed, double gain = 1.0) {
  cv::Mat f;
  img.convertTo(f, CV_32FC3, gain);
  cv::Mat n(img.size(), CV_32FC3);
  cv::RNG(seed).fill(n, cv::RNG::NORMAL, 0, 1.0);
  f += n;
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}

// Left and right images: background texture B seen at disparity kD (left pixel x sees B(x),
// right pixel x sees B(x + kD)); optionally the square at kDsq and the shadow (B darkened to
// 45 % over kShadow, the same surface in both views).
void pair(bool square, bool shadow, unsigned seed, cv::Mat* left, cv::Mat* right, double right_gain = 1.0) {
  cv::Mat b = texture(3, kW + kDsq + 2);
  b(kFlat).setTo(cv::Scalar(120, 110, 100));
  if (shadow) {
    cv::Mat roi = b(kShadow);
    roi.convertTo(roi, CV_8UC3, 0.45);
  }
  const cv::Mat s = texture(11, kW + kDsq + 2);
  cv::Mat l(kH, kW, CV_8UC3), r(kH, kW, CV_8UC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      l.at<cv::Vec3b>(y, x) = square && kSquare.contains(cv::Point(x, y)) ? s.at<cv::Vec3b>(y, x) : b.at<cv::Vec3b>(y, x);
      const bool sq = square && kSquare.contains(cv::Point(x + kDsq, y));
      r.at<cv::Vec3b>(y, x) = sq ? s.at<cv::Vec3b>(y, x + kDsq) : b.at<cv::Vec3b>(y, x + kD);
    }
  *left = addNoise(l, seed);
  *right = addNoise(r, seed + 1000, right_gain);
}

double meanIn(const cv::Mat1f& e, const cv::Rect& r) { return cv::mean(e(r))[0]; }

TEST(BackgroundGeometry, EvidenceSeparatesBackgroundFromNearerObject) {
  cv::Mat l, r;
  pair(true, true, 1, &l, &r, 0.8);  // the right camera 20 % darker: census does not mind
  const cv::Mat1f disp(kH, kW, static_cast<float>(kD));
  const GeometryEvidenceParams p;
  const cv::Mat1f e = backgroundGeometryEvidence(l, r, disp, true, p);
  // Inside the square (4 px from its edges): a nearer disparity fits.
  EXPECT_LT(meanIn(e, cv::Rect(kSquare.x + 4, kSquare.y + 4, kSquare.width - 8, kSquare.height - 8)), -0.9);
  // Textured background, shadow included (it darkens both views alike), away from the square
  // and from the left border (where the right match leaves the image).
  EXPECT_GT(meanIn(e, cv::Rect(kShadow.x + 3, kShadow.y + 3, kShadow.width - 6, kShadow.height - 6)), 0.9);
  EXPECT_GT(meanIn(e, cv::Rect(12, 4, 24, 12)), 0.9);
  // Untextured patch: undecided.
  EXPECT_LT(std::abs(meanIn(e, cv::Rect(kFlat.x + 8, kFlat.y + 6, kFlat.width - 16, kFlat.height - 12))), 0.3);
  // Unknown background disparity: no evidence.
  cv::Mat1f unknown(kH, kW, std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(cv::countNonZero(backgroundGeometryEvidence(l, r, unknown, true, p)), 0);
  // The right view as reference, with its own background disparity.
  const cv::Mat1f er = backgroundGeometryEvidence(r, l, disp, false, p);
  EXPECT_LT(meanIn(er, cv::Rect(kSquare.x - kDsq + 4, kSquare.y + 4, kSquare.width - 8, kSquare.height - 8)), -0.9);
  EXPECT_GT(meanIn(er, cv::Rect(4, 50, 20, 12)), 0.9);
  // Bad input: all zero, no throw.
  EXPECT_EQ(cv::countNonZero(backgroundGeometryEvidence(l, r(cv::Rect(0, 0, 50, 50)), disp, true, p)), 0);
  GeometryEvidenceParams bad;
  bad.census_window = 4;
  EXPECT_FALSE(bad.validate().empty());
  bad.census_window = 5;
  bad.fine_census_window = 7;  // the second window must not be wider
  EXPECT_FALSE(bad.validate().empty());
  bad.fine_census_window = 0;  // one window only
  EXPECT_TRUE(bad.validate().empty());
}

// Two textured bars d_bar px (disparity) in front of the plane with a 6 px gap between them,
// columns [kGap0, kGap1) of the left image.
constexpr int kGap0 = 46, kGap1 = 52;
const cv::Rect kBars(34, 16, 30, 40);

void barsPair(int d_bar, cv::Mat* left, cv::Mat* right) {
  const cv::Mat b = texture(3, kW + d_bar + 2), t = texture(11, kW + d_bar + 2);
  auto onBar = [&](int x, int y) { return kBars.contains(cv::Point(x, y)) && (x < kGap0 || x >= kGap1); };
  cv::Mat l(kH, kW, CV_8UC3), r(kH, kW, CV_8UC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      l.at<cv::Vec3b>(y, x) = onBar(x, y) ? t.at<cv::Vec3b>(y, x) : b.at<cv::Vec3b>(y, x);
      r.at<cv::Vec3b>(y, x) = onBar(x + d_bar, y) ? t.at<cv::Vec3b>(y, x + d_bar) : b.at<cv::Vec3b>(y, x + kD);
    }
  *left = addNoise(l, 5);
  *right = addNoise(r, 1005);
}

// Bars 3 px in front, the gap's background seen in both views: the 5x5 census of a gap pixel
// also compares bar pixels, the 3x3 one fewer; with both windows the gap leans to background.
// Shiftable windows (the best box holding the pixel), where the second window was chosen.
TEST(BackgroundGeometry, SecondWindowKeepsAThinGapBackground) {
  cv::Mat l, r;
  barsPair(kD + 3, &l, &r);
  const cv::Mat1f disp(kH, kW, static_cast<float>(kD));
  GeometryEvidenceParams one;
  one.fine_census_window = 0;
  one.shiftable_windows = true;
  GeometryEvidenceParams both;  // 5x5 and 3x3
  both.shiftable_windows = true;
  // The gap's columns whose background the right view sees too (left x + 3 on the gap there).
  const cv::Rect gap(kGap0, kBars.y + 4, kGap1 - kGap0 - 3, kBars.height - 8);
  const double e_one = meanIn(backgroundGeometryEvidence(l, r, disp, true, one), gap);
  const double e_both = meanIn(backgroundGeometryEvidence(l, r, disp, true, both), gap);
  std::printf("thin gap: evidence 5x5 %.3f, 5x5 + 3x3 %.3f\n", e_one, e_both);
  const cv::Rect bar(kBars.x + 3, kBars.y + 4, kGap0 - kBars.x - 6, kBars.height - 8);
  EXPECT_LT(meanIn(backgroundGeometryEvidence(l, r, disp, true, both), bar), -0.5);  // the bars stay nearer
  // Measured -0.229 and +0.103 (fixed seeds): one window calls the gap nearer, both do not.
  EXPECT_LT(e_one, -0.1);
  EXPECT_GT(e_both, 0.05);
}

// Bars 8 px in front: the right view sees none of the gap's background (the right bar covers
// it there), so no disparity matches a gap pixel well. A shiftable box of a gap pixel next to a
// bar lies mostly on the bar and matches at the bar's disparity; the centred box (default)
// holds more of the gap's own pixels, so the gap looks less nearer (creature_box's legs,
// docs/segmentation.md).
TEST(BackgroundGeometry, CentredWindowsLeanAHiddenGapLessNearer) {
  cv::Mat l, r;
  barsPair(kD + 8, &l, &r);
  const cv::Mat1f disp(kH, kW, static_cast<float>(kD));
  GeometryEvidenceParams shiftable;
  shiftable.shiftable_windows = true;
  const GeometryEvidenceParams centred;
  ASSERT_FALSE(centred.shiftable_windows);
  const cv::Rect gap(kGap0, kBars.y + 4, kGap1 - kGap0, kBars.height - 8);
  const double e_shift = meanIn(backgroundGeometryEvidence(l, r, disp, true, shiftable), gap);
  const double e_centred = meanIn(backgroundGeometryEvidence(l, r, disp, true, centred), gap);
  std::printf("hidden gap: evidence shiftable %.3f, centred %.3f\n", e_shift, e_centred);
  const cv::Rect bar(kBars.x + 3, kBars.y + 4, kGap0 - kBars.x - 6, kBars.height - 8);
  EXPECT_LT(meanIn(backgroundGeometryEvidence(l, r, disp, true, centred), bar), -0.5);  // the bars stay nearer
  EXPECT_GT(e_centred, e_shift + 0.1);
}

TEST(BackgroundGeometry, WarpToRightKeepsTheNearerSurface) {
  cv::Mat1f left(kH, kW, static_cast<float>(kD));
  left(kSquare).setTo(static_cast<float>(kDsq));
  const cv::Mat1f right = warpDisparityToRight(left);
  // Right pixels that see the square (left x = right x + 14) carry its disparity, the others the plane's.
  EXPECT_FLOAT_EQ(right(30, kSquare.x - kDsq + 5), static_cast<float>(kDsq));
  EXPECT_FLOAT_EQ(right(10, 30), static_cast<float>(kD));
  EXPECT_FLOAT_EQ(right(30, kSquare.x + kSquare.width - kD + 3), static_cast<float>(kD));
  // Right of the square's right image, the plane is hidden in the left view: a hole.
  EXPECT_TRUE(std::isnan(right(30, kSquare.x + kSquare.width - kDsq + 2)));
  // The last kD right columns match left columns beyond the image: holes.
  EXPECT_TRUE(std::isnan(right(10, kW - 2)));
}

StereoSegmenter trained(const StereoSegmenterParams& p) {
  StereoSegmenter seg(p);
  for (unsigned i = 0; i < 5; ++i) {
    cv::Mat l, r;
    pair(false, false, 10 + 2 * i, &l, &r);
    EXPECT_TRUE(seg.addBackgroundPair(l, r));
  }
  std::string err;
  EXPECT_TRUE(seg.finishBackground(&err)) << err;
  return seg;
}

TEST(StereoSegmenter, ShadowStaysBackgroundWithGeometryOnly) {
  const StereoSegmenterParams p;
  StereoSegmenter with = trained(p);
  ASSERT_TRUE(with.setBackgroundDisparity(cv::Mat1f(kH, kW, static_cast<float>(kD))));
  EXPECT_TRUE(with.hasGeometry());
  StereoSegmenterParams old;
  old.background_cut.shadow_weight = 0;
  old.background_cut.change_weight = 0;
  old.background_cut.geometry_weight = 0;
  old.background_cut.compensate_exposure = false;
  old.use_geometry = false;
  StereoSegmenter without = trained(old);
  cv::Mat l, r;
  pair(false, true, 99, &l, &r);  // a shadow, no object
  const StereoSegmentation a = with.segment(l, r), b = without.segment(l, r);
  ASSERT_TRUE(a.ok && b.ok) << a.error << b.error;
  const double area = kShadow.area();
  EXPECT_LT(cv::countNonZero(a.left_mask(kShadow)), 0.05 * area);
  EXPECT_GT(cv::countNonZero(b.left_mask(kShadow)), 0.5 * area);  // colour alone: the shadow is foreground
  EXPECT_FALSE(a.left_evidence.empty());
  EXPECT_TRUE(b.left_evidence.empty());
  // The square in front, with the shadow beside it: found in both views.
  pair(true, true, 101, &l, &r);
  for (int k = 0; k < 2; ++k) {
    const StereoSegmentation s = with.segment(l, r);
    ASSERT_TRUE(s.ok) << s.error;
    cv::Mat1b truth_l(kH, kW, uchar(0)), truth_r(kH, kW, uchar(0));
    truth_l(kSquare).setTo(255);
    truth_r(cv::Rect(kSquare.x - kDsq, kSquare.y, kSquare.width, kSquare.height)).setTo(255);
    EXPECT_GE(scoreMask(s.left_mask, truth_l).iou, 0.9) << "pass " << k;
    EXPECT_GE(scoreMask(s.right_mask, truth_r).iou, 0.9) << "pass " << k;
    EXPECT_LT(cv::countNonZero(s.left_mask(kShadow)), 0.05 * area);
  }
}

TEST(BackgroundCutExposure, ExposureChangeIsMeasuredAndUndone) {
  BackgroundCutParams p, raw;
  raw.compensate_exposure = false;
  BackgroundCut seg(p), plain(raw);
  for (unsigned i = 0; i < 5; ++i) {
    cv::Mat l, r, lb;
    pair(false, false, 10 + 2 * i, &l, &r);
    l.convertTo(lb, CV_8UC3, 1.0 + 0.03 * ((i % 3) - 1.0));  // the empty frames flicker by +-3 %
    ASSERT_TRUE(seg.addBackgroundFrame(lb));
    ASSERT_TRUE(plain.addBackgroundFrame(lb));
  }
  ASSERT_TRUE(seg.finishBackground());
  ASSERT_TRUE(plain.finishBackground());
  cv::Mat l, r, lb;
  pair(false, false, 77, &l, &r);
  l.convertTo(lb, CV_8UC3, 1.2 * 0.97);  // 20 % brighter than the first empty frame
  const SegmentationResult a = seg.segment(lb), b = plain.segment(lb);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR(seg.lastExposure(), 1.2, 0.01);
  EXPECT_LT(cv::countNonZero(a.mask), 0.01 * kW * kH);
  std::printf("exposure +20 %%: %d px foreground compensated, %d px without\n", cv::countNonZero(a.mask), cv::countNonZero(b.mask));
  EXPECT_GT(cv::countNonZero(b.mask), 0.1 * kW * kH);
}

TEST(StereoSegmenter, BadInputAndMog2) {
  StereoSegmenterParams p;
  StereoSegmenter seg = trained(p);
  std::string err;
  EXPECT_FALSE(seg.setBackgroundDisparity(cv::Mat1f(), cv::Mat1f(), &err));
  EXPECT_FALSE(seg.setBackgroundDisparity(cv::Mat1f(kH, kW, 6.f), cv::Mat1f(10, 10, 6.f), &err));
  EXPECT_FALSE(seg.hasGeometry());
  cv::Mat l, r;
  pair(false, false, 5, &l, &r);
  EXPECT_FALSE(seg.segment(l, r(cv::Rect(0, 0, 40, 40))).ok);
  p.backend = "grabcut";
  EXPECT_FALSE(p.validate().empty());
  StereoSegmenter unknown(p);
  EXPECT_FALSE(unknown.addBackgroundPair(l, r, &err));
  // mog2 never uses the geometry (no evidence), but segments.
  StereoSegmenterParams m;
  m.backend = "mog2";
  StereoSegmenter mog = trained(m);
  ASSERT_TRUE(mog.setBackgroundDisparity(cv::Mat1f(kH, kW, 6.f)));
  pair(true, false, 7, &l, &r);
  const StereoSegmentation s = mog.segment(l, r);
  ASSERT_TRUE(s.ok) << s.error;
  EXPECT_TRUE(s.left_evidence.empty());
  EXPECT_GT(cv::countNonZero(s.left_mask(kSquare)), 0.8 * kSquare.area());
  BackgroundCutParams bc;
  bc.shadow_weight = 0.7;
  bc.change_weight = 0.4;
  EXPECT_FALSE(bc.validate().empty());
}

}  // namespace
