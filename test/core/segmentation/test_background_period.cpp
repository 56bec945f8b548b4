// Background period by stamp (include/fluid_in_video/common/background_period.h, issue 8 live mode): which received
// pairs build the background model when pairs are dropped during the empty-scene frames.
#include "fluid_in_video/common/background_period.h"

#include <gtest/gtest.h>

using fiv::BackgroundPeriod;
using fiv::BackgroundPeriodParams;
using D = BackgroundPeriod::Decision;

namespace {
constexpr double kT = 0.1;  // s, 10 Hz
double stamp(int frame) { return 100.0 + (frame - 1) * kT; }  // frame 1 is the first
}  // namespace

// Nothing dropped: exactly the first 5 pairs, then the period is complete.
TEST(BackgroundPeriod, FirstFiveOfAnUndroppedSequence) {
  BackgroundPeriod p;
  for (int f = 1; f <= 5; ++f) {
    EXPECT_FALSE(p.complete());
    EXPECT_EQ(p.classify(stamp(f)), D::kBackground) << "frame " << f;
  }
  EXPECT_TRUE(p.complete());
  EXPECT_EQ(p.received(), 5);
  EXPECT_EQ(p.classify(stamp(6)), D::kForeground);
  EXPECT_NEAR(p.period(), kT, 1e-9);
}

// The brief's case: pairs 2 and 3 dropped, no other stamp seen. Pairs 1, 4, 5 are background
// (3 received, fewer than 5: not complete), pair 6 is foreground and every later one too.
TEST(BackgroundPeriod, SecondAndThirdDropped) {
  BackgroundPeriod p;
  EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
  EXPECT_EQ(p.classify(stamp(4)), D::kBackground);
  EXPECT_EQ(p.classify(stamp(5)), D::kBackground);
  EXPECT_EQ(p.received(), 3);
  EXPECT_FALSE(p.complete());
  EXPECT_EQ(p.classify(stamp(6)), D::kForeground);
  EXPECT_EQ(p.received(), 3);
  p.close();
  for (int f = 7; f <= 12; ++f) EXPECT_EQ(p.classify(stamp(f)), D::kForeground);
  // A looped bag restarts at frame 1: the model is kept, those pairs are foreground now.
  EXPECT_EQ(p.classify(stamp(1)), D::kForeground);
}

// The old counting rule took the 4th and 5th received pairs (frames 6, 7) as background when
// two were dropped; by stamp, frame 6 and 7 are foreground even when 4 and 5 are dropped too.
TEST(BackgroundPeriod, NeverAFrameAfterThePeriod) {
  BackgroundPeriod p;
  EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
  EXPECT_EQ(p.classify(stamp(2)), D::kBackground);  // period known from here
  EXPECT_EQ(p.classify(stamp(6)), D::kForeground);
  EXPECT_EQ(p.classify(stamp(7)), D::kForeground);
  EXPECT_EQ(p.received(), 2);
}

// Every pair between 1 and 7 dropped: from image stamps alone the gap looks like one period
// (the documented limitation); the camera_info stamps or frame_period resolve it.
TEST(BackgroundPeriod, LongGapResolvedByCameraInfoOrFramePeriod) {
  {
    BackgroundPeriod p;
    EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
    EXPECT_EQ(p.classify(stamp(7)), D::kBackground);  // ambiguous without other stamps
  }
  {
    BackgroundPeriod p;
    for (int f = 1; f <= 7; ++f) p.observe(stamp(f));  // camera_info of every frame
    EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
    EXPECT_EQ(p.classify(stamp(7)), D::kForeground);
  }
  {
    BackgroundPeriodParams bp;
    bp.frame_period = kT;
    BackgroundPeriod p(bp);
    EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
    EXPECT_EQ(p.classify(stamp(7)), D::kForeground);
  }
  {
    BackgroundPeriodParams bp;
    bp.duration = 0.25;  // s: frames 1..3
    BackgroundPeriod p(bp);
    EXPECT_EQ(p.classify(stamp(1)), D::kBackground);
    EXPECT_EQ(p.classify(stamp(3)), D::kBackground);
    EXPECT_EQ(p.classify(stamp(4)), D::kForeground);
  }
}

// The first two pairs never arrive but their camera_info does (seen live at 4x on walker.bag):
// the sequence starts at frame 1, so 3, 4, 5 are background and 6, 7 foreground. Counting from
// the first received pair (frame 3) would take 6 and 7 as background.
TEST(BackgroundPeriod, FirstPairsDroppedCameraInfoSeen) {
  BackgroundPeriod p;
  p.observe(stamp(1));
  p.observe(stamp(2));
  for (int f = 3; f <= 5; ++f) EXPECT_EQ(p.classify(stamp(f)), D::kBackground) << "frame " << f;
  EXPECT_EQ(p.classify(stamp(6)), D::kForeground);
  EXPECT_EQ(p.classify(stamp(7)), D::kForeground);
  EXPECT_EQ(p.received(), 3);
  EXPECT_NEAR(p.start(), stamp(1), 1e-9);
}

// A node that sees only camera_info of the empty frames and its first pair after them has no
// background pair at all (received 0): the caller must not learn from that pair.
TEST(BackgroundPeriod, FirstPairAfterThePeriod) {
  BackgroundPeriod p;
  for (int f = 1; f <= 6; ++f) p.observe(stamp(f));
  EXPECT_EQ(p.classify(stamp(8)), D::kForeground);
  EXPECT_EQ(p.received(), 0);
}

// Jittered stamps (+-10 % of a period) still give the first 5 frames.
TEST(BackgroundPeriod, JitteredStamps) {
  const double jitter[] = {0.0, 0.01, -0.008, 0.009, -0.01, 0.007, -0.004};
  BackgroundPeriod p;
  int bg = 0;
  for (int f = 1; f <= 7; ++f)
    if (p.classify(stamp(f) + jitter[f - 1]) == D::kBackground) ++bg;
  EXPECT_EQ(bg, 5);
}

TEST(BackgroundPeriod, Validate) {
  BackgroundPeriodParams bp;
  EXPECT_EQ(bp.validate(), "");
  bp.frames = 0;
  EXPECT_NE(bp.validate(), "");
  bp.frames = 3;
  bp.frame_period = -1;
  EXPECT_NE(bp.validate(), "");
}
