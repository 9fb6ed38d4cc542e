// The elliptical head tracker computes the gradient only where its scores read it (for training speed).
// A score must not depend on that: the same as with the whole frame's gradient, at every place
// (borders included), whatever was scored before on the frame.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "support/test_support.hpp"
#include "train/elliptical_head_tracker.hpp"

namespace headtrack::train {
namespace {

cv::Mat test_frame(uint64_t seed) {
  cv::Mat img(120, 160, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  cv::ellipse(img, cv::Point(70, 60), cv::Size(20, 26), 0, 0, 360, cv::Scalar(230), 2);
  return img;
}

TEST(HeadTrackerGradient, ScoresAreThoseOfTheWholeFrame) {
  const cv::Mat frame = test_frame(test::seed());
  EllipticalHeadTracker whole(40, 52);
  whole.set_frame(frame);
  // A search over every centre computes the gradient of the whole frame.
  (void)whole.search({frame.cols / 2, frame.rows / 2}, frame.cols, frame.rows);

  EllipticalHeadTracker lazy(40, 52);
  std::mt19937 rng(static_cast<uint32_t>(test::seed()));
  for (int i = 0; i < 200; ++i) {
    // Centres inside, near the borders, and outside the image.
    const cv::Point c(static_cast<int>(rng() % 200) - 20, static_cast<int>(rng() % 160) - 20);
    if (i % 3 == 0) lazy.set_frame(frame);  // sometimes a fresh frame, sometimes a grown region
    EXPECT_EQ(lazy.score(c), whole.score(c)) << "centre " << c;
  }
  // Searches after scores, and in a second frame of the same size.
  lazy.set_frame(frame);
  for (int y : {0, 30, 60, 119}) {
    EXPECT_EQ(lazy.search({70, y}, 20, 0), whole.search({70, y}, 20, 0)) << "row " << y;
  }
  const cv::Mat other = test_frame(test::seed() + 1);
  whole.set_frame(other);
  (void)whole.search({80, 60}, 160, 120);
  lazy.set_frame(other);
  EXPECT_EQ(lazy.search({72, 58}, 8, 6), whole.search({72, 58}, 8, 6));
  EXPECT_EQ(lazy.score({5, 5}), whole.score({5, 5}));
}

TEST(HeadTrackerGradient, TheFrameIsCopied) {
  cv::Mat frame = test_frame(test::seed());
  EllipticalHeadTracker a(40, 52), b(40, 52);
  a.set_frame(frame);
  b.set_frame(frame.clone());
  frame.setTo(0);  // the caller reuses its buffer before the search
  EXPECT_EQ(a.search({70, 60}, 10, 4), b.search({70, 60}, 10, 4));
  EXPECT_EQ(a.score({70, 60}), b.score({70, 60}));
  EXPECT_GT(a.score({70, 60}), 0.0);
}

}  // namespace
}  // namespace headtrack::train
