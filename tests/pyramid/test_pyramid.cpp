#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "pyramid/pyramid.hpp"
#include "support/test_support.hpp"

namespace headtrack::pyramid {
namespace {

const PyramidConfig k320{cv::Size(320, 240)};

TEST(Pyramid, SizesAndScalesOfTheTwoReductions) {
  const Pyramid p(k320);
  ASSERT_EQ(p.levels(), 3);
  EXPECT_EQ(p.size(0), cv::Size(320, 240));
  EXPECT_EQ(p.size(1), cv::Size(267, 200));  // 266.7 x 200
  EXPECT_EQ(p.size(2), cv::Size(223, 167));  // 222.5 x 166.7
  EXPECT_DOUBLE_EQ(p.scale(0).x, 1.0);
  EXPECT_DOUBLE_EQ(p.scale(1).y, 1.2);
  EXPECT_NEAR(p.scale(1).x, 1.2, 0.002);
  EXPECT_NEAR(p.scale(2).x, 1.44, 0.01);
  EXPECT_NEAR(p.scale(2).y, 1.44, 0.01);
  const Pyramid three({cv::Size(640, 480), 1.2, 3});
  EXPECT_EQ(three.levels(), 4);
  EXPECT_EQ(three.size(3), cv::Size(370, 278));
}

TEST(Pyramid, ProcessIsChainedInterLinearIntoTheCallersBuffers) {
  const Pyramid p(k320);
  cv::Mat in(240, 320, CV_8UC1);
  cv::randu(in, 0, 256);
  std::array<cv::Mat, 2> out{cv::Mat(200, 267, CV_8UC1), cv::Mat(167, 223, CV_8UC1)};
  const uint8_t* buffers[2] = {out[0].data, out[1].data};
  p.process(in, out);
  EXPECT_EQ(out[0].data, buffers[0]);  // written in place, nothing reallocated
  EXPECT_EQ(out[1].data, buffers[1]);
  cv::Mat l1, l2;
  cv::resize(in, l1, cv::Size(267, 200), 0, 0, cv::INTER_LINEAR);
  cv::resize(l1, l2, cv::Size(223, 167), 0, 0, cv::INTER_LINEAR);
  EXPECT_EQ(cv::norm(out[0], l1, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(out[1], l2, cv::NORM_INF), 0.0);
  // Empty outputs are allocated at the right sizes.
  std::array<cv::Mat, 2> fresh;
  p.process(in, fresh);
  EXPECT_EQ(fresh[1].size(), cv::Size(223, 167));
}

// A smooth blob at a known sub-pixel place in level 0: its centroid at each level, mapped back, lands
// on the same place.
TEST(Pyramid, CoordinatesMapBetweenLevels) {
  const Pyramid p(k320);
  std::mt19937_64 rng(test::seed());
  std::uniform_real_distribution<double> ux(60, 260), uy(60, 180);
  for (int trial = 0; trial < 10; ++trial) {
    const cv::Point2d c(ux(rng), uy(rng));
    cv::Mat in(240, 320, CV_8UC1);
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        const double r2 = (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y);
        in.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(250 * std::exp(-r2 / (2 * 6.0 * 6.0)));
      }
    std::array<cv::Mat, 2> out;
    p.process(in, out);
    for (int level = 1; level <= 2; ++level) {
      const cv::Mat& img = out[static_cast<size_t>(level - 1)];
      double sw = 0, sx = 0, sy = 0;
      for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
          const double v = img.at<uint8_t>(y, x);
          sw += v, sx += v * x, sy += v * y;
        }
      const cv::Point2d found(sx / sw, sy / sw);
      const cv::Point2d back = p.to_base(found, level);
      EXPECT_NEAR(back.x, c.x, 0.15) << "level " << level;
      EXPECT_NEAR(back.y, c.y, 0.15) << "level " << level;
      const cv::Point2d there = p.from_base(c, level);
      EXPECT_NEAR(there.x, found.x, 0.1);
      const cv::Point2d round_trip = p.to_base(p.from_base(c, level), level);
      EXPECT_NEAR(round_trip.x, c.x, 1e-9);
      EXPECT_NEAR(round_trip.y, c.y, 1e-9);
    }
  }
}

TEST(Pyramid, WindowsGrowByTheLevelScale) {
  const Pyramid p(k320);
  // The 48 x 80 face window at level 2 covers about 69 x 115 level-0 pixels (1.44 x).
  const cv::Rect r = p.rect_to_base(cv::Rect(20, 30, 48, 80), 2);
  EXPECT_NEAR(r.width, 48 * p.scale(2).x, 0.5 + 1e-9);
  EXPECT_NEAR(r.height, 80 * p.scale(2).y, 0.5 + 1e-9);
  EXPECT_NEAR(r.x, 20 * p.scale(2).x, 1.0);
  EXPECT_EQ(p.rect_to_base(cv::Rect(20, 30, 48, 80), 0), cv::Rect(20, 30, 48, 80));
  // The whole of a level is the whole image.
  EXPECT_EQ(p.rect_to_base(cv::Rect(cv::Point(0, 0), p.size(2)), 2), cv::Rect(0, 0, 320, 240));
}

// A measurement, not a check: both reductions of a 320 x 240 frame, median of 200 runs.
TEST(Pyramid, PrintsTheTimeOfBothReductions) {
  const Pyramid p(k320);
  cv::Mat in(240, 320, CV_8UC1);
  cv::randu(in, 0, 256);
  std::array<cv::Mat, 2> out;
  p.process(in, out);
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    p.process(in, out);
    t.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  std::printf(
      "[pyramid] 320x240 -> 267x200 -> 223x167 (cv::resize INTER_LINEAR, OpenCV threads %d): median %.1f "
      "us\n",
      cv::getNumThreads(), t[t.size() / 2]);
  EXPECT_EQ(out[1].size(), cv::Size(223, 167));
}

TEST(Pyramid, RejectsBadInput) {
  EXPECT_THROW(Pyramid({cv::Size(320, 240), 1.0, 2}), std::invalid_argument);
  EXPECT_THROW(Pyramid({cv::Size(0, 240), 1.2, 2}), std::invalid_argument);
  const Pyramid p(k320);
  std::array<cv::Mat, 2> out;
  EXPECT_THROW(p.process(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), out), std::invalid_argument);
  EXPECT_THROW(p.process(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0)), out), std::invalid_argument);
  std::array<cv::Mat, 1> too_few;
  EXPECT_THROW(p.process(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)), too_few), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::pyramid
