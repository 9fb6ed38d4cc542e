// Shading calibration (thesis 4.2.3): averaging with the 3x3 median, the corrected white field's
// flatness on frames of a shaded sensor, and the calibration folder.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "headtrack/kernels/cpu.hpp"
#include "sensor_model.hpp"
#include "shading/shading_calibration.hpp"
#include "support/test_support.hpp"

namespace headtrack::shading {
namespace {

namespace fs = std::filesystem;
using test::flatness;
using test::Sensor;
using test::SensorParams;

constexpr double kWhiteTarget = 190;  // grey matte board: centre of the raw white field about 200

struct Result {
  double before = 0;       // std/mean of the raw white field
  double after = 0;        // std/mean of the corrected white field
  double after_frame = 0;  // std/mean of one corrected frame (temporal noise and impulses included)
};

// Calibrates one camera from `frames` black and white frames of `sensor`, then corrects fresh white frames
// (never seen by the calibration). The white field is the mean of those frames, raw and corrected: the
// temporal noise and impulses of single frames are no shading and average out of it.
Result calibrate_and_measure(Sensor& sensor, const SensorParams& p, int frames, MedianOptions median,
                             const kernels::Table& k = kernels::active()) {
  FrameAverager black(p.size, median), white(p.size, median);
  for (int i = 0; i < frames; ++i) black.add(sensor.frame(0));
  for (int i = 0; i < frames; ++i) white.add(sensor.frame(kWhiteTarget));
  const ShadingCorrection corr(black.average(), white.average(), 230.0, k);
  const int kFresh = 32;
  cv::Mat raw_sum = cv::Mat::zeros(p.size, CV_64F), out_sum = raw_sum.clone();
  Result r;
  for (int i = 0; i < kFresh; ++i) {
    const cv::Mat raw = sensor.frame(kWhiteTarget);
    cv::Mat out;
    corr.apply(raw, out);
    cv::accumulate(raw, raw_sum);
    cv::accumulate(out, out_sum);
    r.after_frame += flatness(out) / kFresh;
  }
  r.before = flatness(raw_sum);
  r.after = flatness(out_sum);
  return r;
}

TEST(ShadingCalibration, AveragerAppliesTheMedianThenTheMean) {
  const cv::Size size(16, 8);
  FrameAverager avg(size, MedianOptions{});
  cv::Mat a(size, CV_8UC1, cv::Scalar(100)), b(size, CV_8UC1, cv::Scalar(103));
  a.at<uint8_t>(3, 5) = 255;  // an impulse: the median removes it
  avg.add(a);
  avg.add(b);
  EXPECT_EQ(avg.count(), 2);
  const cv::Mat m = avg.average();
  EXPECT_EQ(m.type(), CV_8UC1);
  EXPECT_EQ(m.at<uint8_t>(3, 5), 102);  // (100 + 103) / 2 = 101.5 rounds to 102
  EXPECT_EQ(m.at<uint8_t>(0, 0), 102);
  EXPECT_THROW(avg.add(cv::Mat(size, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(avg.add(cv::Mat(cv::Size(8, 8), CV_8UC1)), std::invalid_argument);
}

TEST(ShadingCalibration, ThresholdedMedianKeepsTheFixedPatternButRemovesImpulses) {
  cv::Mat f(8, 8, CV_8UC1, cv::Scalar(100));
  f.at<uint8_t>(2, 2) = 104;  // fixed pattern: kept with threshold 10, smoothed by the plain median
  f.at<uint8_t>(5, 5) = 0;    // pepper
  cv::Mat plain, thresholded, none;
  median_filter(f, MedianOptions{0}, plain);
  median_filter(f, MedianOptions{10}, thresholded);
  median_filter(f, MedianOptions{-1}, none);
  EXPECT_EQ(plain.at<uint8_t>(2, 2), 100);
  EXPECT_EQ(plain.at<uint8_t>(5, 5), 100);
  EXPECT_EQ(thresholded.at<uint8_t>(2, 2), 104);
  EXPECT_EQ(thresholded.at<uint8_t>(5, 5), 100);
  EXPECT_EQ(cv::norm(none, f, cv::NORM_INF), 0);
}

// The goal: the corrected white field is flat within 1% (std/mean), against what it was before.
// The thesis's median smooths each calibration frame, so what it can correct is the shading that varies
// over more than a pixel (vignetting, illumination, smooth gain and offset) and a per-pixel fixed
// pattern only as large as typical sensors have (PRNU 0.5%, DSNU 0.5 grey levels).
TEST(ShadingCalibration, CorrectedWhiteFieldIsFlatWithinOnePercent) {
  SensorParams p;
  p.prnu = 0.005;
  p.dsnu = 0.5;
  Sensor sensor(p, test::seed());
  const Result r = calibrate_and_measure(sensor, p, 512, MedianOptions{});
  std::printf(
      "white field std/mean: before %.2f%%, after %.2f%% (one corrected frame %.2f%%; 512 frames, 3x3 "
      "median, %s kernel)\n",
      100 * r.before, 100 * r.after, 100 * r.after_frame, kernels::active().names.shade_row);
  EXPECT_GT(r.before, 0.08);  // the vignetting is there to be corrected
  EXPECT_LT(r.after, 0.01);
}

// A sensor with a strong per-pixel fixed pattern (PRNU 2%, DSNU 2 grey levels): the plain median blurs
// the pattern out of BLACK and WHITE, so it survives the correction; the thresholded median keeps it
// and removes only impulses, and the field comes out flat again.
TEST(ShadingCalibration, StrongFixedPatternNeedsTheThresholdedMedian) {
  SensorParams p;
  p.prnu = 0.02;
  p.dsnu = 2.0;
  Sensor s1(p, test::seed());
  Sensor s2(p, test::seed());
  const Result plain = calibrate_and_measure(s1, p, 256, MedianOptions{0});
  const Result thresholded = calibrate_and_measure(s2, p, 256, MedianOptions{24});
  std::printf(
      "strong fixed pattern: before %.2f%%, after plain median %.2f%%, after thresholded median %.2f%%\n",
      100 * plain.before, 100 * plain.after, 100 * thresholded.after);
  EXPECT_GT(plain.after, 0.015);
  EXPECT_LT(thresholded.after, 0.01);
}

// Every kernel level gives the same correction (the kernel tests check the kernels bit for bit; this is
// the calibration's end of it).
TEST(ShadingCalibration, SameResultOnEveryKernelLevel) {
  SensorParams p;
  p.size = {96, 64};
  Sensor sensor(p, test::seed());
  FrameAverager black(p.size, {}), white(p.size, {});
  for (int i = 0; i < 16; ++i) black.add(sensor.frame(0));
  for (int i = 0; i < 16; ++i) white.add(sensor.frame(kWhiteTarget));
  const cv::Mat raw = sensor.frame(kWhiteTarget);
  cv::Mat ref;
  ShadingCorrection(black.average(), white.average(), 230.0, kernels::table_for(kernels::CpuLevel::kScalar))
      .apply(raw, ref);
  for (auto level : {kernels::CpuLevel::kSse2, kernels::CpuLevel::kAvx2, kernels::CpuLevel::kAvx512}) {
    cv::Mat out;
    ShadingCorrection(black.average(), white.average(), 230.0, kernels::table_for(level)).apply(raw, out);
    EXPECT_EQ(cv::norm(out, ref, cv::NORM_INF), 0) << std::string(kernels::level_name(level));
  }
}

// A stereo source of `n` flat-target frames from two sensors (left and right differ).
class SensorSource : public io::FrameSource {
 public:
  SensorSource(const SensorParams& p, double a, int64_t n, uint64_t seed)
      : p_(p), a_(a), n_(n), left_(p, seed), right_(p, seed + 1) {}
  cv::Size size() const override { return p_.size; }
  double fps() const override { return 100; }
  int64_t frame_count() const override { return n_; }
  std::string describe() const override { return a_ == 0 ? "memory:black" : "memory:white"; }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override {
    if (next_ >= n_) return false;
    left = left_.frame(a_);
    right = right_.frame(a_ * 0.9);  // the right camera a little darker
    info.frame_id = next_++;
    return true;
  }

 private:
  SensorParams p_;
  double a_;
  int64_t n_, next_ = 0;
  Sensor left_, right_;
};

TEST(ShadingFolder, CalibrateSaveLoadAndCorrectBothCameras) {
  SensorParams p;
  p.size = {64, 48};
  p.prnu = 0.005;
  p.dsnu = 0.5;
  SensorSource black(p, 0, 40, test::seed()), white(p, kWhiteTarget, 40, test::seed());
  CalibrateOptions o;
  o.max_frames = 32;  // "up to": the recordings hold 40
  int progress_calls = 0;
  const ShadingCalibration c = calibrate(black, white, o, [&](const char*, int, int total) {
    EXPECT_EQ(total, 32);
    ++progress_calls;
  });
  EXPECT_EQ(progress_calls, 64);
  EXPECT_EQ(c.info.black_frames, 32);
  EXPECT_EQ(c.info.white_source, "memory:white");
  test::TempDir dir;
  const fs::path out = dir.path() / "shading";
  save_shading(c, out);
  for (const char* f :
       {"left_black.png", "left_white.png", "right_black.png", "right_white.png", "shading.yml"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // Only the folder itself: no staging folder left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  const ShadingCalibration back = load_shading(out);
  EXPECT_EQ(back.size, c.size);
  EXPECT_EQ(cv::norm(back.left_white, c.left_white, cv::NORM_INF), 0);  // PNG is lossless
  EXPECT_EQ(cv::norm(back.right_black, c.right_black, cv::NORM_INF), 0);
  EXPECT_EQ(back.info.created, c.info.created);
  EXPECT_EQ(back.info.black_frames, 32);
  EXPECT_DOUBLE_EQ(back.info.constant, 230.0);
  // The right white field is darker but both come out at the constant after correction.
  for (Camera cam : {Camera::kLeft, Camera::kRight}) {
    const ShadingCorrection corr = back.correction(cam);
    cv::Mat out_img;
    corr.apply(back.white(cam), out_img);
    EXPECT_NEAR(cv::mean(out_img)[0], 229.5, 1.0);
  }
  // A second save to the same folder fails unless asked to overwrite, and leaves the folder whole.
  EXPECT_THROW(save_shading(c, out), std::runtime_error);
  EXPECT_NO_THROW(load_shading(out));
  save_shading(c, out, /*overwrite=*/true);
  EXPECT_NO_THROW(load_shading(out));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no io::InputError";
  return {};
}

TEST(ShadingFolder, BadInputIsNamed) {
  SensorParams p;
  p.size = {32, 24};
  SensorSource black(p, 0, 4, 1), white(p, kWhiteTarget, 4, 2), empty(p, kWhiteTarget, 0, 3);
  // Swapped recordings: "white" darker than "black".
  EXPECT_NE(message_of([&] { calibrate(white, black, {}); }).find("not brighter"), std::string::npos);
  SensorSource black2(p, 0, 4, 1);
  EXPECT_NE(
      message_of([&] { calibrate(black2, empty, {}); }).find("white recording memory:white has no frames"),
      std::string::npos);
  SensorParams q = p;
  q.size = {40, 24};
  SensorSource other(q, kWhiteTarget, 4, 4), black3(p, 0, 4, 1);
  EXPECT_NE(message_of([&] { calibrate(black3, other, {}); }).find("is 32x24 but white recording"),
            std::string::npos);

  SensorSource b(p, 0, 4, 1), w(p, kWhiteTarget, 4, 2);
  const ShadingCalibration c = calibrate(b, w, {});
  test::TempDir dir;
  const fs::path out = dir.path() / "s";
  EXPECT_NE(message_of([&] { load_shading(out); }).find("no such shading calibration folder"),
            std::string::npos);
  save_shading(c, out);
  fs::remove(out / "right_white.png");
  EXPECT_NE(
      message_of([&] { load_shading(out); }).find((out / "right_white.png").string() + ": no such file"),
      std::string::npos);
  cv::imwrite((out / "right_white.png").string(), cv::Mat(24, 31, CV_8UC1, cv::Scalar(200)));
  EXPECT_NE(message_of([&] { load_shading(out); }).find("is 31x24, but shading.yml says 32x24"),
            std::string::npos);
  cv::imwrite((out / "right_white.png").string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar(200)));
  EXPECT_NE(message_of([&] { load_shading(out); }).find("not an 8-bit grayscale image"), std::string::npos);
  std::ofstream(out / "right_white.png") << "garbage";
  EXPECT_NE(message_of([&] { load_shading(out); }).find("right_white.png: cannot decode the image"),
            std::string::npos);
  std::ofstream(out / "shading.yml") << "%YAML:1.0\n---\nwhat: x\n";
  EXPECT_NE(message_of([&] { load_shading(out); }).find("shading.yml: missing 'image_size'"),
            std::string::npos);
  std::ofstream(out / "shading.yml") << "%YAML:1.0\n---\nimage_size: [32, 24]\nconstant: 300\n";
  EXPECT_NE(message_of([&] { load_shading(out); }).find("'constant' = 300 is outside"), std::string::npos);
}

}  // namespace
}  // namespace headtrack::shading
