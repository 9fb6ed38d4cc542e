// The camera-independent parts of capture: the camera spec and pairing by timestamp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>
#include <vector>

#include "capture/backend.hpp"
#include "capture/capture_types.hpp"
#include "capture/timestamp_pairer.hpp"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"

namespace headtrack::capture {
namespace {

using ::testing::HasSubstr;

TEST(CameraSpec, ParsesPairAndSideBySideWhateverTheBackend) {
  const auto p = parse_camera_spec("aravis:127.0.0.1,127.0.0.2");
  EXPECT_EQ(p.backend, "aravis");
  EXPECT_EQ(p.layout, CameraSpec::Layout::kPair);
  EXPECT_EQ(p.left, "127.0.0.1");
  EXPECT_EQ(p.right, "127.0.0.2");
  const auto s = parse_camera_spec("v4l2-sbs:/dev/video0");
  EXPECT_EQ(s.backend, "v4l2");
  EXPECT_EQ(s.layout, CameraSpec::Layout::kSideBySide);
  EXPECT_EQ(s.left, "/dev/video0");
  EXPECT_TRUE(s.right.empty());
}

TEST(CameraSpec, RejectsMalformedSpecsNamingThem) {
  for (const char* bad : {"aravis:", "aravis:one", "aravis:a,", "aravis:,b", "aravis:a,b,c", "aravis:a,a",
                          "aravis-sbs:", "aravis-sbs:a,b", "no-prefix"}) {
    try {
      parse_camera_spec(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const io::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(bad)) << bad;
    }
  }
}

TEST(CaptureStats, CountsDropsByReason) {
  CaptureStats s;
  s.dropped[static_cast<size_t>(FrameDrop::kIncomplete)] = 3;
  s.dropped[static_cast<size_t>(FrameDrop::kStale)] = 2;
  EXPECT_EQ(s.dropped_total(), 5);
  EXPECT_EQ(s.dropped_for(FrameDrop::kIncomplete), 3);
  EXPECT_STREQ(frame_drop_name(FrameDrop::kPartnerLost), "partner_lost");
}

StampedFrame at(int64_t t, uintptr_t h) {
  return {t, h};
}

TEST(TimestampPairer, PairsWithinSkewAndDropsTheUnpaired) {
  TimestampPairer p(100, 8);
  std::vector<DroppedFrame> dropped;
  p.push(Side::kLeft, at(1000, 1), dropped);
  EXPECT_FALSE(p.take(dropped).has_value());  // the right frame may still come
  EXPECT_TRUE(dropped.empty());
  p.push(Side::kRight, at(1050, 2), dropped);
  auto pair = p.take(dropped);
  ASSERT_TRUE(pair.has_value());
  EXPECT_EQ(pair->left.handle, 1u);
  EXPECT_EQ(pair->right.handle, 2u);
  EXPECT_TRUE(dropped.empty());

  // Left 2000 lost its partner (right jumps to 3000): dropped as unpaired once right has moved on.
  p.push(Side::kLeft, at(2000, 3), dropped);
  p.push(Side::kRight, at(3000, 4), dropped);
  EXPECT_FALSE(p.take(dropped).has_value());
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0].frame.handle, 3u);
  EXPECT_EQ(dropped[0].reason, FrameDrop::kUnpaired);
  EXPECT_EQ(dropped[0].side, Side::kLeft);
  dropped.clear();
  p.push(Side::kLeft, at(2990, 5), dropped);
  pair = p.take(dropped);
  ASSERT_TRUE(pair.has_value());
  EXPECT_EQ(pair->left.handle, 5u);
  EXPECT_EQ(pair->right.handle, 4u);
}

TEST(TimestampPairer, ReturnsTheNewestPairAndDropsOlderOnesAsStale) {
  TimestampPairer p(10, 8);
  std::vector<DroppedFrame> dropped;
  for (uintptr_t i = 0; i < 3; ++i) {
    p.push(Side::kLeft, at(static_cast<int64_t>(i) * 100, 10 + i), dropped);
    p.push(Side::kRight, at(static_cast<int64_t>(i) * 100 + 5, 20 + i), dropped);
  }
  const auto pair = p.take(dropped);
  ASSERT_TRUE(pair.has_value());
  EXPECT_EQ(pair->left.handle, 12u);
  EXPECT_EQ(pair->right.handle, 22u);
  ASSERT_EQ(dropped.size(), 4u);
  for (const auto& d : dropped) EXPECT_EQ(d.reason, FrameDrop::kStale);
}

TEST(TimestampPairer, BoundsWhatWaitsAndClearsASide) {
  TimestampPairer p(10, 3);
  std::vector<DroppedFrame> dropped;
  for (int i = 0; i < 5; ++i) p.push(Side::kLeft, at(i * 100, static_cast<uintptr_t>(i)), dropped);
  EXPECT_EQ(p.pending(Side::kLeft), 3u);
  ASSERT_EQ(dropped.size(), 2u);
  EXPECT_EQ(dropped[0].frame.handle, 0u);
  EXPECT_EQ(dropped[1].frame.handle, 1u);
  dropped.clear();
  p.push(Side::kLeft, at(50, 9), dropped);  // back in time
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0].reason, FrameDrop::kUnpaired);
  dropped.clear();
  p.clear(Side::kLeft, FrameDrop::kPartnerLost, dropped);
  EXPECT_EQ(p.pending(Side::kLeft), 0u);
  ASSERT_EQ(dropped.size(), 3u);
  for (const auto& d : dropped) EXPECT_EQ(d.reason, FrameDrop::kPartnerLost);
}

// Random streams with losses and jitter: every frame comes back exactly once, paired or dropped,
// and every pair is within the skew.
TEST(TimestampPairer, AccountsForEveryFrame) {
  std::mt19937_64 rng(headtrack::test::seed());
  const int64_t period = 5000, skew = 2500;
  TimestampPairer p(skew, 4);
  std::vector<DroppedFrame> dropped;
  std::vector<int> seen(2000, 0);
  size_t pushed = 0;
  uintptr_t handle = 0;
  for (int i = 0; i < 1000; ++i) {
    for (int s = 0; s < 2; ++s) {
      if (rng() % 10 == 0) continue;  // lost
      const int64_t jitter = static_cast<int64_t>(rng() % 800);
      p.push(static_cast<Side>(s), at(i * period + jitter, handle), dropped);
      ++handle;
      ++pushed;
    }
    if (rng() % 3 == 0) continue;  // the reader is late now and then
    if (auto pair = p.take(dropped)) {
      EXPECT_LE(std::llabs(pair->left.timestamp_ns - pair->right.timestamp_ns), skew);
      seen[pair->left.handle]++;
      seen[pair->right.handle]++;
    }
  }
  for (int s = 0; s < 2; ++s) p.clear(static_cast<Side>(s), FrameDrop::kUnpaired, dropped);
  for (const auto& d : dropped) seen[d.frame.handle]++;
  for (size_t h = 0; h < pushed; ++h) EXPECT_EQ(seen[h], 1) << "frame " << h;
}

}  // namespace
}  // namespace headtrack::capture
