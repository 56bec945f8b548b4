// The compositor's synchronisation by stamp (render/frame_sync.h): what a frame waits for and
// when it stops waiting.
#include "fluid_in_video/render/frame_sync.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using fiv::render::CompositorSync;
using fiv::render::CompositorSyncOptions;
using fiv::render::FrameQueue;
using fiv::render::StampedInputs;
using fiv::render::StampNs;
using fiv::render::UpstreamDrops;

TEST(FrameSync, StreamSettlesByStampOnceItHasDelivered) {
  StampedInputs<int> s(3);
  EXPECT_FALSE(s.active());
  EXPECT_TRUE(s.settled(5));  // never delivered: nothing to wait for
  s.add(4, 40);
  EXPECT_TRUE(s.active());
  EXPECT_FALSE(s.settled(5));  // 5 may still come
  EXPECT_TRUE(s.settled(4));
  EXPECT_TRUE(s.settled(3));  // a newer one is there: 3 will not come
  s.add(7, 70);
  EXPECT_TRUE(s.settled(5));
  ASSERT_NE(s.atOrBefore(6), nullptr);
  EXPECT_EQ(*s.atOrBefore(6), 40);
  EXPECT_EQ(*s.atOrBefore(7), 70);
  EXPECT_EQ(s.atOrBefore(3), nullptr);
  EXPECT_EQ(s.at(6), nullptr);
  s.add(8, 80);
  s.add(9, 90);  // keeps the newest 3
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(s.at(4), nullptr);
}

TEST(FrameSync, EraseBeforeKeepsTheNewestAtOrBeforeOnRequest) {
  StampedInputs<int> a(10), b(10);
  for (StampNs t : {1, 3, 5}) {
    a.add(t, int(t));
    b.add(t, int(t));
  }
  a.eraseBefore(4, false);  // depth: this frame's only
  EXPECT_EQ(a.size(), 1u);
  EXPECT_EQ(a.atOrBefore(4), nullptr);
  b.eraseBefore(4, true);  // fluid: the newest at or before the frame stays
  EXPECT_EQ(b.size(), 2u);
  ASSERT_NE(b.atOrBefore(4), nullptr);
  EXPECT_EQ(*b.atOrBefore(4), 3);
  b.eraseBefore(5, true);
  EXPECT_EQ(b.size(), 1u);
  EXPECT_EQ(*b.at(5), 5);
}

TEST(FrameSync, FramesLeaveInOrderWhenReadyOrTimedOut) {
  FrameQueue<int> q(10, 2.0);
  std::vector<std::pair<int, bool>> out;
  const auto release = [&](int f, StampNs, bool timed_out) { out.push_back({f, timed_out}); };
  StampedInputs<int> depth(30);
  depth.add(0, 0);  // the stream is active
  const auto ready = [&](StampNs s) { return depth.settled(s); };
  q.push(1, 10, 0.0, release);
  q.push(2, 20, 0.5, release);
  q.flush(1.0, ready, release);
  EXPECT_TRUE(out.empty());
  depth.add(20, 2);  // the second frame's input; the first one's will not come
  q.flush(1.0, ready, release);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], std::make_pair(1, false));
  EXPECT_EQ(out[1], std::make_pair(2, false));
  q.push(3, 30, 2.0, release);
  q.flush(3.9, ready, release);
  EXPECT_EQ(out.size(), 2u);
  q.flush(4.1, ready, release);  // more than 2 s later: leaves without its input
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[2], std::make_pair(3, true));
  EXPECT_EQ(q.size(), 0u);
}

TEST(FrameSync, AFullQueueReleasesItsOldestFrames) {
  FrameQueue<int> q(2, 100.0);
  std::vector<int> out;
  const auto release = [&](int f, StampNs stamp, bool timed_out) {
    EXPECT_EQ(stamp, f);
    EXPECT_FALSE(timed_out);
    out.push_back(f);
  };
  for (int f = 1; f <= 4; ++f) q.push(f, f, 0.0, release);
  EXPECT_EQ(out, (std::vector<int>{1, 2}));
  EXPECT_EQ(q.size(), 2u);
}

TEST(FrameSync, UpstreamDropsFromTheChainsCounters) {
  UpstreamDrops d("segmentation stereo");
  EXPECT_FALSE(d.observe("fluid", 1, 5, 0.0));  // not in the chain
  EXPECT_FALSE(d.observe("stereo", 1, 0, 12.0));
  EXPECT_TRUE(d.observe("stereo", 2, 1, 0.0));  // one more drop
  EXPECT_FALSE(d.observe("stereo", 3, 1, 10.0));
  EXPECT_TRUE(d.dropped(2));
  EXPECT_FALSE(d.dropped(3));
  // A first report: a drop when it has drops and no processing time.
  EXPECT_FALSE(d.observe("segmentation", 4, 3, 8.0));
  EXPECT_TRUE(d.observe("segmentation", 5, 4, 0.0));
  UpstreamDrops late("segmentation");
  EXPECT_TRUE(late.observe("segmentation", 6, 2, 0.0));
  UpstreamDrops few("stereo", 2);  // keeps the newest stamps only
  for (StampNs t = 1; t <= 3; ++t) few.observe("stereo", t, unsigned(t), 0.0);
  EXPECT_FALSE(few.dropped(1));
  EXPECT_TRUE(few.dropped(3));
}

TEST(FrameSync, CompositorFramesWaitForTheirFluidAndDepth) {
  CompositorSyncOptions o;
  o.chain_stages = "stereo";
  CompositorSync<int, int, int, int> sync(o);
  std::vector<int> out;
  const auto release = [&](int f, StampNs, bool) { out.push_back(f); };
  EXPECT_TRUE(sync.ready(10));  // no input stream has delivered: nothing to wait for
  sync.liquid.add(5, 1);
  sync.depths.add(5, 1);
  sync.push(10, 10, 0.0, release);
  sync.push(20, 20, 0.0, release);
  sync.flush(0.1, release);
  EXPECT_TRUE(out.empty());
  sync.liquid.add(10, 2);
  EXPECT_FALSE(sync.volumeMissing(10));
  EXPECT_TRUE(sync.volumeMissing(20));
  sync.flush(0.1, release);
  EXPECT_TRUE(out.empty());  // the depth of 10 is still missing
  sync.depths.add(10, 2);
  sync.flush(0.1, release);
  EXPECT_EQ(out, (std::vector<int>{10}));
  sync.done(10);
  EXPECT_EQ(sync.depths.size(), 1u);
  EXPECT_EQ(sync.liquid.size(), 1u);  // the volume of 10 stays for the next frames
  sync.drops.observe("stereo", 20, 1, 0.0);  // stereo dropped 20: no depth, no fluid will come
  sync.flush(0.1, release);
  EXPECT_EQ(out, (std::vector<int>{10, 20}));
  sync.smoke.add(30, 3);  // liquid and smoke are one stream: a smoke volume of 30 will do
  sync.depths.add(30, 3);
  EXPECT_TRUE(sync.ready(30));
  EXPECT_FALSE(sync.volumeMissing(30));
  CompositorSyncOptions fluid_only = o;
  fluid_only.wait_for_depth = false;
  CompositorSync<int, int, int, int> f(fluid_only);
  f.depths.add(1, 1);
  EXPECT_TRUE(f.ready(30));
  f.surfaces.add(1, 1);
  EXPECT_FALSE(f.ready(30));
}

TEST(FrameSync, LiveKeepsTheNewestDepthAtOrBeforeTheFrame) {
  CompositorSync<int, int, int, int> sync;
  sync.depths.add(5, 1);
  sync.depths.add(7, 2);
  sync.depths.add(12, 3);
  sync.done(10, /*keep_latest_depth=*/true);  // a live frame of 10 drew the depth of 7
  EXPECT_EQ(sync.depths.size(), 2u);
  ASSERT_NE(sync.depths.atOrBefore(11), nullptr);
  EXPECT_EQ(*sync.depths.atOrBefore(11), 2);
  sync.done(12);  // offline: only the frame's own depth is ever drawn
  EXPECT_EQ(sync.depths.size(), 1u);
  EXPECT_EQ(sync.depths.atOrBefore(11), nullptr);
}

}  // namespace
