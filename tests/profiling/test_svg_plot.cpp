// The plots' axis ticks for any range a log can hold (issue 14, finding 2: stage times of 8e18 ns made
// nice_ticks add a step below the spacing of doubles forever, 4.2 GB and then bad_alloc).
#include <gtest/gtest.h>

#include <cmath>

#include "profiling/svg_plot.hpp"

namespace headtrack::profiling::svg {
namespace {

TEST(NiceTicks, RoundStepsOverAnOrdinaryRange) {
  const auto t = nice_ticks(0, 100, 5);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t.front(), 0);
  EXPECT_EQ(t.back(), 100);
}

TEST(NiceTicks, ARangeFinerThanTheSpacingOfDoublesEnds) {
  // 8e15 us, hi = lo + 1: the step (0.2) is below the spacing of doubles there (1).
  for (const double lo : {8e15, 8e18, 1e300, -8e15}) {
    const auto t = nice_ticks(lo, lo + std::abs(lo) * 1e-16 + 1, 8);
    EXPECT_GE(t.size(), 1u);
    EXPECT_LE(t.size(), 1001u);
    for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
  }
  EXPECT_LE(nice_ticks(0, 1e308, 8).size(), 20u);
  EXPECT_EQ(nice_ticks(5, 5, 8).size(), 1u);
  EXPECT_TRUE(nice_ticks(NAN, 1, 8).empty());
}

}  // namespace
}  // namespace headtrack::profiling::svg
