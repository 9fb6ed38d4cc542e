#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "support/test_support.hpp"
#include "train/elliptical_head_tracker.hpp"
#include "train/training_collector.hpp"

namespace headtrack::train {
namespace {

TEST(EllipticalHeadTracker, FindsTheCentreOfADrawnEllipse) {
  cv::Mat img(200, 220, CV_8UC1, cv::Scalar(60));
  const cv::Point truth(117, 103);
  cv::ellipse(img, truth, cv::Size(24, 40), 0, 0, 360, cv::Scalar(200), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  EllipticalHeadTracker t(48, 80);
  t.set_frame(img);
  const cv::Point found = t.search({105, 95}, 24, 40);
  EXPECT_LE(std::abs(found.x - truth.x), 1) << found;
  EXPECT_LE(std::abs(found.y - truth.y), 1) << found;
  EXPECT_GT(t.score(truth), 2 * t.score({truth.x + 12, truth.y}));
}

TEST(EllipticalHeadTracker, RejectsBadInput) {
  EXPECT_THROW(EllipticalHeadTracker(2, 80), std::invalid_argument);
  EllipticalHeadTracker t(48, 80);
  EXPECT_THROW(t.set_frame(cv::Mat(10, 10, CV_8UC3)), std::invalid_argument);
}

// A real face (ORL) with a soft elliptical edge, moving slowly along x over a real textured background
// (Middlebury tsukuba), as a user does during training.
struct Scene {
  cv::Mat background, face, mask;
  Scene(const std::filesystem::path& data) {
    background =
        cv::imread((data / "stereo/middlebury2001_2003/tsukuba/im2.png").string(), cv::IMREAD_GRAYSCALE);
    cv::Mat orl = cv::imread((data / "faces/orl/s1/1.pgm").string(), cv::IMREAD_GRAYSCALE);
    if (background.empty() || orl.empty()) return;
    cv::resize(orl, face, cv::Size(56, 84), 0, 0, cv::INTER_AREA);
    mask = cv::Mat::zeros(face.size(), CV_32F);
    // The silhouette the user fits the ellipse to: the ellipse of the 48 x 80 face window.
    cv::ellipse(mask, cv::Point(28, 42), cv::Size(24, 40), 0, 0, 360, cv::Scalar(1.0), cv::FILLED);
    cv::GaussianBlur(mask, mask, cv::Size(7, 7), 2.0);
  }
  bool ok() const { return !background.empty() && !face.empty(); }

  cv::Mat render(cv::Point centre, double gain) const {
    cv::Mat out;
    background.convertTo(out, CV_32F);
    const cv::Rect r(centre.x - face.cols / 2, centre.y - face.rows / 2, face.cols, face.rows);
    cv::Mat f;
    face.convertTo(f, CV_32F, gain);
    cv::Mat roi = out(r);
    roi = roi.mul(1.0 - mask) + f.mul(mask);
    cv::Mat gray;
    out.convertTo(gray, CV_8U);
    return gray;
  }
};

TEST(TrainingCollector, FollowsAFaceMovingSlowlyAcrossARealBackground) {
  const auto data = headtrack::test::data_dir();
  if (!data) HEADTRACK_MISSING() << headtrack::test::data_dir_hint();
  const Scene scene(*data);
  ASSERT_TRUE(scene.ok()) << "tsukuba/im2.png or orl/s1/1.pgm missing in " << *data;
  std::mt19937 rng(static_cast<uint32_t>(headtrack::test::seed()));
  std::uniform_real_distribution<double> jitter(0.97, 1.03);
  const int frames = 160;
  auto truth = [](int i) {
    return cv::Point(190 + static_cast<int>(std::lround(45 * std::sin(i / 25.0))), 150);
  };
  // The user's ellipse is placed by hand, a few pixels off the face's centre: that placement is the
  // reference the collector keeps (training_collector.hpp), so it must follow the face at that offset.
  const cv::Point placed(4, -3);
  TrainingCollector collector(truth(0) + placed, cv::Size(48, 80), frames);
  int worst = 0, corrected = 0;
  std::vector<int> errors;
  for (int i = 0; i < frames; ++i) {
    const TrainingStep& s = collector.add(scene.render(truth(i), jitter(rng)));
    const cv::Point reference = truth(i) + placed;
    worst = std::max(worst, std::abs(s.centre.x - reference.x));
    errors.push_back(std::abs(s.centre.x - reference.x));
    if (std::getenv("HEADTRACK_TEST_VERBOSE")) {
      std::printf("%d reference %d centre %d inc %d ell %d corr %d\n", i, reference.x, s.centre.x,
                  s.incremental.x, s.elliptical.x, int{s.corrected});
    }
    EXPECT_LE(std::abs(s.centre.y - reference.y), 2) << "frame " << i;
    corrected += s.corrected;
  }
  EXPECT_TRUE(collector.full());
  EXPECT_EQ(collector.training_set().count(), static_cast<size_t>(frames));
  // Within w/8 everywhere (the median-of-four lag of the head tracker on a face moving 2 px a frame:
  // training_collector.hpp), and on the face most of the time.
  EXPECT_LE(worst, 48 / 8) << "largest x error over the sequence";
  std::nth_element(errors.begin(), errors.begin() + frames / 2, errors.end());
  EXPECT_LE(errors[frames / 2], 1) << "median x error";
  EXPECT_LE(corrected, frames / 3) << "the head tracker corrected the training net too often";
  std::printf("training collector: largest x error %d px over %d frames, %d elliptical corrections\n", worst,
              frames, corrected);
  EXPECT_THROW(collector.add(scene.render(truth(0), 1.0)), std::invalid_argument);
}

TEST(TrainingCollector, RefusesAFaceLargerThanTheFrame) {
  TrainingCollector c({10, 10}, cv::Size(48, 80), 4);
  EXPECT_THROW(c.add(cv::Mat(60, 40, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::train
