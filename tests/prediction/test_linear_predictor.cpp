#include <gtest/gtest.h>

#include "prediction/linear_predictor.hpp"

namespace headtrack::prediction {
namespace {

TEST(LinearPredictor, OnePositionPredictsItself) {
  LinearPredictor<cv::Point2d> p;
  EXPECT_FALSE(p.has_value());
  p.update({100, 50});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p.next(), cv::Point2d(100, 50));
}

TEST(LinearPredictor, NextIsCurrentPlusTheLastStep) {
  LinearPredictor<cv::Point2d> p;
  p.update({100, 50});
  p.update({104, 47});
  EXPECT_EQ(p.next(), cv::Point2d(108, 44));  // thesis 5.2 (10): current + (current - previous)
  p.update({106, 47});
  EXPECT_EQ(p.next(), cv::Point2d(108, 47));  // only the last two positions count
}

TEST(LinearPredictor, FollowsConstantVelocityExactlyAndResets) {
  LinearPredictor<double> d;  // the disparity of the stereo search
  for (int i = 0; i < 10; ++i) {
    if (i >= 2) {
      EXPECT_DOUBLE_EQ(d.next(), 20.0 + 0.5 * i);
    }
    d.update(20.0 + 0.5 * i);
  }
  d.reset();
  EXPECT_FALSE(d.has_value());
  d.update(7.0);
  EXPECT_DOUBLE_EQ(d.next(), 7.0);  // no step from before the reset
}

TEST(PredictedWindow, IsTwiceTheFaceAroundThePredictionClippedToTheImage) {
  const cv::Size face(48, 80), image(320, 240);
  EXPECT_EQ(predicted_window({160, 120}, face, image), cv::Rect(112, 40, 96, 160));
  EXPECT_EQ(predicted_window({160.4, 119.6}, face, image), cv::Rect(112, 40, 96, 160));
  EXPECT_EQ(predicted_window({20, 30}, face, image), cv::Rect(0, 0, 68, 110));
  EXPECT_EQ(predicted_window({310, 230}, face, image), cv::Rect(262, 150, 58, 90));
  EXPECT_EQ(predicted_window({-100, -100}, face, image), cv::Rect());
}

}  // namespace
}  // namespace headtrack::prediction
