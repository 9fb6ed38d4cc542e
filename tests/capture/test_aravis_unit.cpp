// The Aravis backend's plain logic, without cameras: the region and rate policy (region_policy.hpp) and
// the trigger moments its fake cameras share.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

#include "capture/aravis/region_policy.hpp"
#include "capture/aravis/trigger_moments.hpp"

namespace headtrack::capture {
namespace {

const cv::Size kFull{320, 240};

TEST(RegionPolicy, RoundsToTheCamerasIncrementsCoveringTheWantedRegion) {
  EXPECT_EQ(round_region({10, 7, 33, 21}, {}, kFull), cv::Rect(10, 7, 33, 21));
  RegionIncrements inc{{4, 2}, {16, 8}};
  // Offsets down to 8 and 6; sizes up from the rounded offsets to cover x 10..43, y 7..28.
  EXPECT_EQ(round_region({10, 7, 33, 21}, inc, kFull), cv::Rect(8, 6, 48, 24));
  // Cut at the frame's edge.
  EXPECT_EQ(round_region({300, 230, 20, 10}, inc, kFull), cv::Rect(300, 230, 20, 10));
}

TEST(RegionPolicy, AMoveKeepsTheSizeAndAnythingElseIsNot) {
  const RegionIncrements one;
  const cv::Rect present(100, 50, 60, 40);
  EXPECT_EQ(move_target(present, {120, 60, 60, 40}, one, kFull), cv::Point(120, 60));
  EXPECT_FALSE(move_target(present, {120, 60, 64, 40}, one, kFull)) << "a new width";
  EXPECT_FALSE(move_target(present, {120, 60, 60, 30}, one, kFull)) << "a new height";
  EXPECT_FALSE(move_target(present, {280, 60, 60, 40}, one, kFull)) << "would leave the frame";
  EXPECT_FALSE(move_target({}, {120, 60, 60, 40}, one, kFull)) << "no present region";
  // With increments the present size may be up to one offset and one size step wider than wanted.
  const RegionIncrements inc{{4, 4}, {8, 8}};
  EXPECT_EQ(move_target({96, 48, 64, 48}, {103, 57, 55, 38}, inc, kFull), cv::Point(100, 56));
  EXPECT_FALSE(move_target({96, 48, 80, 48}, {103, 57, 55, 38}, inc, kFull)) << "too wide a region";
}

TEST(RegionPolicy, TheRegionRateIsTheLowestOfTheRegionRateAndTheCamerasBounds) {
  EXPECT_EQ(region_rate(false, 200, 500, {300.0, 400.0}), 200) << "the full frame keeps the full-frame rate";
  EXPECT_EQ(region_rate(true, 200, 500, {std::nullopt, std::nullopt}), 500);
  EXPECT_EQ(region_rate(true, 200, 500, {450.0, std::nullopt}), 450);
  EXPECT_EQ(region_rate(true, 200, 500, {450.0, 420.0}), 420);
}

TEST(RateBook, EachPairCountsAtTheRateItsHalvesWereReadWith) {
  const cv::Rect full({0, 0}, kFull), a(100, 50, 60, 40), b(110, 50, 60, 40), c(10, 10, 80, 60);
  RateBook book(200, {200, 200}, full, full);
  book.count_pair(full, full);
  // A region with the region rate.
  book.set_rate(500, {500, 499}, {true, true});
  book.note_regions(a, a);
  book.count_pair(full, full);  // read before the change: still the full-frame rate
  book.count_pair(a, a);
  // A move keeps the rate; a half between the moves' offset writes matches a setting by its size.
  book.note_regions(b, b);
  book.count_pair(a, b);
  book.count_pair(cv::Rect(110, 45, 60, 40), b);
  // Back to the full frame, and a pair whose halves belong to settings of two rates.
  book.set_rate(200, {200, 200}, {true, false});
  book.note_regions(full, full);
  book.count_pair(a, full);
  book.count_pair(c, c);  // a region of no setting and of no size seen: unknown
  EXPECT_EQ(book.present_rate(), 200);
  CaptureStats s;
  book.fill(s);
  ASSERT_EQ(s.rates.size(), 2u);
  EXPECT_EQ(s.rates[0].asked, 200);
  EXPECT_EQ(s.rates[0].pairs, 2);
  EXPECT_EQ(s.rates[0].times_set, 2);
  EXPECT_EQ(s.rates[1].asked, 500);
  EXPECT_EQ(s.rates[1].pairs, 3);
  EXPECT_EQ(s.rates[1].taken[1], 499);
  EXPECT_EQ(s.rate_changes, 2);
  EXPECT_EQ(s.rate_unknown, 2);
}

// Two cameras triggered together get one moment; what one of them misses or answers twice does not
// shift the two apart (with a trigger count per camera, the retrigger below left them one apart for
// good, as seen in the live software-trigger test on a loaded machine).
// One stamp per moment; a new moment's a window after the last one's at least, so that frames of two
// moments never pair by timestamp (half a period apart at most).
TEST(TriggerMoments, AMomentsFramesShareOneStampAndMomentsLieAWindowApart) {
  constexpr int64_t ms = 1'000'000;
  TriggerMoments m(5 * ms);
  const int left = 0, right = 0;
  auto a = m.take(&left, 0), b = m.take(&right, 4 * ms);
  EXPECT_EQ(a.index, 0u);
  EXPECT_EQ(b.index, 0u);
  EXPECT_EQ(a.stamp_ns, 0);
  EXPECT_EQ(b.stamp_ns, 0);
  // The left camera answered the trigger twice: its second frame, 4.5 ms after its first, is a moment
  // of its own, stamped at 5 ms (so it cannot pair with the right camera's frame stamped 0).
  const auto c = m.take(&left, 4 * ms + 500'000);
  EXPECT_EQ(c.index, 1u);
  EXPECT_EQ(c.stamp_ns, 5 * ms);
  const auto d = m.take(&right, 6 * ms);
  EXPECT_EQ(d.index, 1u);
  EXPECT_EQ(d.stamp_ns, 5 * ms);
  // Later moments keep their own time.
  const auto e = m.take(&left, 30 * ms);
  EXPECT_EQ(e.index, 2u);
  EXPECT_EQ(e.stamp_ns, 30 * ms);
}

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
