// Two runs' poses compared field by field, the doubles bit for bit (the runners, the window-only and
// the full-frame front end must agree exactly).
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "track/tracker.hpp"

namespace headtrack::test {

inline bool same_bits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

inline void expect_identical(const std::vector<track::Pose>& expected, const std::vector<track::Pose>& seen,
                             const std::string& what) {
  ASSERT_EQ(expected.size(), seen.size()) << what;
  for (size_t i = 0; i < expected.size(); ++i) {
    const track::Pose &a = expected[i], &b = seen[i];
    SCOPED_TRACE(what + ", frame " + std::to_string(i));
    EXPECT_EQ(a.frame_id, b.frame_id);
    EXPECT_EQ(a.mode, b.mode);
    EXPECT_EQ(a.side, b.side);
    EXPECT_EQ(a.located, b.located);
    EXPECT_EQ(a.valid, b.valid);
    for (const auto& [x, y] :
         {std::pair{a.raw_mm.x, b.raw_mm.x}, std::pair{a.raw_mm.y, b.raw_mm.y},
          std::pair{a.raw_mm.z, b.raw_mm.z}, std::pair{a.smoothed_mm.x, b.smoothed_mm.x},
          std::pair{a.smoothed_mm.y, b.smoothed_mm.y}, std::pair{a.smoothed_mm.z, b.smoothed_mm.z},
          std::pair{a.confidence, b.confidence}, std::pair{a.centre.x, b.centre.x},
          std::pair{a.centre.y, b.centre.y}, std::pair{a.disparity, b.disparity}}) {
      EXPECT_TRUE(same_bits(x, y)) << x << " vs " << y;
    }
    EXPECT_EQ(a.window, b.window);
    EXPECT_EQ(a.level, b.level);
    EXPECT_EQ(a.stereo, b.stereo);
    EXPECT_EQ(a.evaluations, b.evaluations);
  }
}

}  // namespace headtrack::test
