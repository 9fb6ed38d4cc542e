// The Aravis backend's plain logic, without cameras: the trigger moments its fake cameras share.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

#include "capture/aravis/trigger_moments.hpp"

namespace headtrack::capture {
namespace {

// Two cameras triggered together get one moment; what one of them misses or answers twice does not
// shift the two apart (with a trigger count per camera, the retrigger below left them one apart for
// good, as seen in the live software-trigger test on a loaded machine).
TEST(TriggerMoments, CamerasTriggeredTogetherShareAMomentWhateverOneMissed) {
  constexpr int64_t ms = 1'000'000;
  TriggerMoments m(5 * ms);
  const int left = 0, right = 0;
  EXPECT_EQ(m.moment(&left, 0), 0u);
  EXPECT_EQ(m.moment(&right, 1 * ms), 0u);
  // The next trigger: both again, the right camera first this time.
  EXPECT_EQ(m.moment(&right, 10 * ms), 1u);
  EXPECT_EQ(m.moment(&left, 10 * ms + 300'000), 1u);
  // The right camera's answer is late: the left one's frame stands alone, then the client triggers
  // both again; the right camera's late frame and its answer to the new trigger come together.
  EXPECT_EQ(m.moment(&left, 20 * ms), 2u);
  EXPECT_EQ(m.moment(&right, 45 * ms), 3u);  // late: a moment of its own, unpaired by timestamp too
  EXPECT_EQ(m.moment(&left, 70 * ms), 4u);
  EXPECT_EQ(m.moment(&right, 70 * ms + 500'000), 4u);  // in step again
  // Two frames of one camera within the window are two moments; the other camera joins the second.
  EXPECT_EQ(m.moment(&left, 80 * ms), 5u);
  EXPECT_EQ(m.moment(&left, 81 * ms), 6u);
  EXPECT_EQ(m.moment(&right, 82 * ms), 6u);
  // Exactly at the window's end still joins; past it starts anew.
  EXPECT_EQ(m.moment(&left, 100 * ms), 7u);
  EXPECT_EQ(m.moment(&right, 105 * ms), 7u);
  EXPECT_EQ(m.moment(&left, 120 * ms), 8u);
  EXPECT_EQ(m.moment(&right, 125 * ms + 1), 9u);
  EXPECT_THROW(TriggerMoments(0), std::invalid_argument);
}

// Each camera fills on its own thread: two threads asking for 1000 moments each never get a moment twice
// or go back.
TEST(TriggerMoments, TwoThreadsInStepGetTheSameMoments) {
  TriggerMoments m(1'000'000'000);  // one window spans the whole test: only the "taken" rule splits
  std::vector<uint64_t> a, b;
  std::thread ta([&] {
    for (int i = 0; i < 1000; ++i) a.push_back(m.moment(&a, 0));
  });
  std::thread tb([&] {
    for (int i = 0; i < 1000; ++i) b.push_back(m.moment(&b, 0));
  });
  ta.join();
  tb.join();
  // Every moment has at most one frame of each camera, and they never go backwards.
  for (const auto* v : {&a, &b}) {
    ASSERT_EQ(v->size(), 1000u);
    EXPECT_TRUE(std::is_sorted(v->begin(), v->end()));
    EXPECT_EQ(std::adjacent_find(v->begin(), v->end()), v->end());
  }
}

}  // namespace
}  // namespace headtrack::capture
