#include "fluid_in_video/common/newest_slot.h"

#include <gtest/gtest.h>

#include <vector>

namespace fiv {
namespace {

TEST(NewestSlot, TheNewestFrameRunsTheOthersAreGivenUp) {
  NewestSlot<int> slot;
  std::vector<int> ran;
  auto work = [&](int k) { return [&ran, k] { ran.push_back(k); }; };

  const auto p1 = slot.put(1, work(1));
  EXPECT_FALSE(p1.replaced);
  EXPECT_TRUE(p1.schedule);  // the first frame asks for a run
  const auto p2 = slot.put(2, work(2));
  EXPECT_TRUE(p2.replaced);
  EXPECT_EQ(p2.replaced_stamp, 1);
  EXPECT_FALSE(p2.schedule);  // one run is pending already
  const auto p3 = slot.put(3, work(3));
  EXPECT_EQ(p3.replaced_stamp, 2);
  EXPECT_FALSE(p3.schedule);

  std::function<void()> w = slot.take();
  ASSERT_TRUE(static_cast<bool>(w));
  w();
  EXPECT_EQ(ran, std::vector<int>({3}));
  EXPECT_FALSE(static_cast<bool>(slot.take()));  // nothing waits

  const auto p4 = slot.put(4, work(4));  // after the run: a new one is scheduled, nothing replaced
  EXPECT_FALSE(p4.replaced);
  EXPECT_TRUE(p4.schedule);
  slot.take()();
  EXPECT_EQ(ran, std::vector<int>({3, 4}));
}

TEST(NewestSlot, AFrameThatArrivesWhileTheRunIsPendingButNothingWaitsIsKept) {
  NewestSlot<int> slot;
  int ran = 0;
  EXPECT_TRUE(slot.put(1, [&] { ran = 1; }).schedule);
  slot.take()();  // the scheduled run took it
  const auto p = slot.put(2, [&] { ran = 2; });
  EXPECT_FALSE(p.replaced);
  EXPECT_TRUE(p.schedule);
  slot.take()();
  EXPECT_EQ(ran, 2);
}

}  // namespace
}  // namespace fiv
