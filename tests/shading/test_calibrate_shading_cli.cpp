// `headtrack calibrate shading` end to end: recordings of a shaded sensor in, the calibration folder out,
// the correction flat on white frames the calibration never saw; bad input named, nothing half-written.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgproc.hpp>

#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "sensor_model.hpp"
#include "shading/shading_calibration.hpp"
#include "support/test_support.hpp"

namespace headtrack::shading {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

// Writes a recording of `n` frames of a flat target of brightness a through two sensors of one seed
// (left and right: the same fixed pattern generator, independent seeds per camera).
void write_recording(const fs::path& dir, const test::SensorParams& p, double a, int n, uint64_t seed) {
  test::Sensor left(p, seed), right(p, seed + 1);
  io::RecordingWriter w(dir, p.size, 100.0, "test sensor");
  for (int i = 0; i < n; ++i) {
    io::FrameInfo info;
    info.frame_id = i;
    info.left_timestamp_ns = info.right_timestamp_ns = i * 10'000'000LL;
    w.write(left.frame(a), right.frame(a), info);
  }
  w.finish();
}

test::CommandResult calibrate(const fs::path& black, const fs::path& white, const fs::path& out,
                              const std::string& extra = "") {
  return test::run_command(q(test::headtrack_binary()) + " calibrate shading --black " + q(black) +
                           " --white " + q(white) + " --out " + q(out) + " " + extra);
}

// std/mean of the mean of the frames after `skip` of a white recording: raw, and corrected with `s`.
std::pair<double, double> white_field(const fs::path& white, int skip, const ShadingCalibration& s,
                                      Camera cam) {
  auto src = io::open_source(white.string());
  const ShadingCorrection corr = s.correction(cam);
  cv::Mat l, r, out;
  io::FrameInfo info;
  cv::Mat raw_sum = cv::Mat::zeros(src->size(), CV_64F), out_sum = raw_sum.clone();
  int n = 0;
  while (src->read(l, r, info)) {
    if (info.frame_id < skip) continue;
    const cv::Mat& f = cam == Camera::kLeft ? l : r;
    corr.apply(f, out);
    cv::accumulate(f, raw_sum);
    cv::accumulate(out, out_sum);
    ++n;
  }
  EXPECT_GT(n, 0);
  return {test::flatness(raw_sum), test::flatness(out_sum)};
}

class ShadingCli : public ::testing::Test {
 protected:
  void SetUp() override {
    p_.prnu = 0.005;
    p_.dsnu = 0.5;
    black_ = tmp_.path() / "black";
    white_ = tmp_.path() / "white";
    out_ = tmp_.path() / "shading";
  }
  size_t entries() const {
    return static_cast<size_t>(std::distance(fs::directory_iterator(tmp_.path()), fs::directory_iterator()));
  }
  test::TempDir tmp_;
  test::SensorParams p_;
  fs::path black_, white_, out_;
};

TEST_F(ShadingCli, CalibratesAndTheCorrectedWhiteFieldIsFlat) {
  const uint64_t seed = test::seed();
  write_recording(black_, p_, 0, 96, seed);
  write_recording(white_, p_, 190, 128, seed);  // frames 96.. are never averaged: the fresh white field
  const auto r = calibrate(black_, white_, out_, "--frames 96");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("averaged 96 black frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote " + out_.string()), std::string::npos) << r.output;
  const ShadingCalibration s = load_shading(out_);
  EXPECT_EQ(s.info.white_frames, 96);
  EXPECT_EQ(s.info.white_source, "recording:" + fs::absolute(white_).lexically_normal().string());
  for (Camera cam : {Camera::kLeft, Camera::kRight}) {
    const auto [before, after] = white_field(white_, 96, s, cam);
    std::printf("%s white field std/mean: before %.2f%%, after %.2f%%\n",
                cam == Camera::kLeft ? "left" : "right", 100 * before, 100 * after);
    EXPECT_GT(before, 0.08);
    EXPECT_LT(after, 0.01);
  }
  // The folder exists now: a second run needs --force, and leaves it whole without.
  const auto again = calibrate(black_, white_, out_, "--frames 8");
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.output.find("already exists (use --force"), std::string::npos) << again.output;
  EXPECT_EQ(load_shading(out_).info.white_frames, 96);
  ASSERT_EQ(calibrate(black_, white_, out_, "--frames 8 --force").status, 0);
  EXPECT_EQ(load_shading(out_).info.white_frames, 8);
  EXPECT_EQ(entries(), 3u);  // black, white, shading: no staging folder left
}

TEST_F(ShadingCli, BadInputIsNamedAndNothingIsWritten) {
  write_recording(black_, p_, 0, 4, 1);
  write_recording(white_, p_, 190, 4, 1);
  // A missing recording.
  auto r = calibrate(tmp_.path() / "nope", white_, out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nope"), std::string::npos) << r.output;
  // Swapped recordings.
  r = calibrate(white_, black_, out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("is not brighter than black recording"), std::string::npos) << r.output;
  // Recordings of different sizes.
  test::SensorParams small = p_;
  small.size = {160, 120};
  write_recording(tmp_.path() / "small", small, 190, 4, 1);
  r = calibrate(black_, tmp_.path() / "small", out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("is 320x240 but white recording"), std::string::npos) << r.output;
  // A recording with a frame missing: the error names the file.
  fs::remove(white_ / "right" / "000002.png");
  r = calibrate(black_, white_, out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("000002.png"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out_));
  EXPECT_EQ(entries(), 3u);  // black, white, small
}

// With the project's own simulator (`headtrack simulate --shading-target`), its sensor model.
TEST_F(ShadingCli, OnSimulatedCalibrationFrames) {
  const std::string sensor =
      "--vignetting 0.45 --noise 1 --gain-sigma 0.005 --offset 12 --offset-sigma 0.5 --seed 7";
  for (const char* target : {"black", "white"}) {
    const auto r =
        test::run_command(q(test::headtrack_binary()) + " simulate --out " + q(tmp_.path() / target) +
                          " --shading-target " + target + " --frames 96 " + sensor);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const auto r = calibrate(black_, white_, out_, "--frames 64");
  ASSERT_EQ(r.status, 0) << r.output;
  const ShadingCalibration s = load_shading(out_);
  for (Camera cam : {Camera::kLeft, Camera::kRight}) {
    const auto [before, after] = white_field(white_, 64, s, cam);
    std::printf("simulated %s white field std/mean: before %.2f%%, after %.2f%%\n",
                cam == Camera::kLeft ? "left" : "right", 100 * before, 100 * after);
    EXPECT_GT(before, 0.05);
    EXPECT_LT(after, 0.01);
  }
}

}  // namespace
}  // namespace headtrack::shading
