// `headtrack calibrate stereo` and `calibrate check` end to end: exit codes, messages, files written or not.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/chessboard.hpp"
#include "calib/stereo_calibration.hpp"
#include "support/test_support.hpp"
#include "synthetic_board.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

test::CommandResult calibrate(const fs::path& pairs, const fs::path& out, const std::string& extra = "") {
  return test::run_command(q(test::headtrack_binary()) + " calibrate stereo --pairs " + q(pairs) +
                           " --board 9x6 --square 25 --out " + q(out) + " " + extra);
}

size_t entries(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    pairs_ = tmp_.path() / "pairs";
    out_dir_ = tmp_.path() / "out";
    fs::create_directories(pairs_);
    fs::create_directories(out_dir_);
    out_ = out_dir_ / "calib.yml";
  }
  void blank_pair(const std::string& name) {
    const cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(128));
    cv::imwrite((pairs_ / ("left" + name + ".png")).string(), grey);
    cv::imwrite((pairs_ / ("right" + name + ".png")).string(), grey);
  }
  test::TempDir tmp_;
  fs::path pairs_, out_dir_, out_;
  test::SyntheticRig rig_;
};

TEST_F(CalibrateCli, CalibratesSkipsAPairWithoutBoardAndReportsIt) {
  rig_.write_pairs(pairs_, 7);
  blank_pair("99");
  const auto r = calibrate(pairs_, out_);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("8 pairs in"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped 99: board 9x6 not found in left99.png and right99.png"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stereo RMS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("per-view RMS"), std::string::npos) << r.output;
  const StereoCalibration c = load_calibration(out_);
  EXPECT_LT(c.quality.rms_px, 0.3);
  EXPECT_EQ(c.quality.view_names.size(), 7u);
  ASSERT_EQ(c.quality.skipped.size(), 1u);
  EXPECT_NE(c.quality.skipped[0].find("99"), std::string::npos);
  EXPECT_NEAR(cv::norm(c.T), 100.0, 1.0);
  EXPECT_EQ(entries(out_dir_), 1u);

  // The calibration checks out on the pairs (check), and an existing calib.yml needs --force.
  const auto check = test::run_command(q(test::headtrack_binary()) + " calibrate check --calib " + q(out_) +
                                       " --pairs " + q(pairs_) + " --square 25");
  ASSERT_EQ(check.status, 0) << check.output;
  EXPECT_NE(check.output.find("mean square"), std::string::npos) << check.output;
  const auto again = calibrate(pairs_, out_);
  EXPECT_EQ(again.status, 1) << again.output;
  EXPECT_NE(again.output.find("already exists (use --force"), std::string::npos) << again.output;
  EXPECT_EQ(calibrate(pairs_, out_, "--force").status, 0);
}

TEST_F(CalibrateCli, TooFewPairsFailsAndWritesNothing) {
  rig_.write_pairs(pairs_, 3);
  blank_pair("99");
  const auto r = calibrate(pairs_, out_);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("headtrack: error: only 3 usable chessboard pair(s), at least 5 needed"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("left99.png"), std::string::npos) << r.output;
  EXPECT_EQ(entries(out_dir_), 0u);
  // With --min-pairs 3 the same folder is enough.
  EXPECT_EQ(calibrate(pairs_, out_, "--min-pairs 3").status, 0);
}

TEST_F(CalibrateCli, UnreadableImageIsNamedAndNothingIsWritten) {
  rig_.write_pairs(pairs_, 6);
  std::ofstream(pairs_ / "left03.png") << "this is not a png";
  const auto r = calibrate(pairs_, out_);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find((pairs_ / "left03.png").string() + ": cannot decode the image"), std::string::npos)
      << r.output;
  EXPECT_EQ(entries(out_dir_), 0u);
}

TEST_F(CalibrateCli, LeftAndRightOfDifferentSizesAreNamed) {
  rig_.write_pairs(pairs_, 6);
  cv::imwrite((pairs_ / "right02.png").string(), cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)));
  const auto r = calibrate(pairs_, out_);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("left02.png is 640x480 but " + (pairs_ / "right02.png").string() + " is 320x240"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(entries(out_dir_), 0u);
}

TEST_F(CalibrateCli, MissingFolderPartnerOrBadFlagsAreNamed) {
  auto r = calibrate(tmp_.path() / "nope", out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nope: no such folder"), std::string::npos) << r.output;
  rig_.write_pairs(pairs_, 5);
  fs::remove(pairs_ / "right04.png");
  r = calibrate(pairs_, out_);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("left04.png: has no right image"), std::string::npos) << r.output;
  r = test::run_command(q(test::headtrack_binary()) + " calibrate stereo --pairs " + q(pairs_) +
                        " --board 9by6 --square 25 --out " + q(out_));
  EXPECT_EQ(r.status, 2);  // a usage error
  EXPECT_NE(r.output.find("--board 9by6: expected COLUMNSxROWS"), std::string::npos) << r.output;
  r = calibrate(pairs_, out_dir_ / "no-such-folder" / "calib.yml");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  r = test::run_command(q(test::headtrack_binary()) + " calibrate stereo --pairs " + q(pairs_) + " --out " +
                        q(out_));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--square"), std::string::npos) << r.output;
  EXPECT_EQ(entries(out_dir_), 0u);
}

TEST_F(CalibrateCli, CorruptCalibYmlIsNamedByCheck) {
  rig_.write_pairs(pairs_, 2);
  save_calibration(rig_.truth, out_);
  std::ifstream in(out_);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Drop the K2 matrix: its name line and the indented lines after it.
  const size_t at = text.find("\nK2:") + 1;
  ASSERT_NE(at, 0u);
  size_t end = text.find('\n', at) + 1;
  while (end < text.size() && text[end] == ' ') end = text.find('\n', end) + 1;
  std::ofstream(out_dir_ / "nok2.yml") << text.substr(0, at) + text.substr(end);
  auto r = test::run_command(q(test::headtrack_binary()) + " calibrate check --calib " +
                             q(out_dir_ / "nok2.yml") + " --pairs " + q(pairs_) + " --square 25");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find((out_dir_ / "nok2.yml").string() + ": missing 'K2'"), std::string::npos)
      << r.output;
  std::ofstream(out_dir_ / "garbage.yml") << "{{{ not yaml";
  r = test::run_command(q(test::headtrack_binary()) + " calibrate check --calib " +
                        q(out_dir_ / "garbage.yml") + " --pairs " + q(pairs_) + " --square 25");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("garbage.yml: line 1: '{' at the start: headtrack reads YAML fields"),
            std::string::npos)
      << r.output;
  // The truth itself checks out: its squares come back 25 mm within a fraction of a percent.
  r = test::run_command(q(test::headtrack_binary()) + " calibrate check --calib " + q(out_) + " --pairs " +
                        q(pairs_) + " --square 25");
  EXPECT_EQ(r.status, 0) << r.output;
}

TEST(CalibrateCliData, OpenCvStereoSampleBelowHalfAPixel) {
  const auto d = test::data_dir();
  if (!d || !fs::is_directory(*d / "calib" / "opencv_stereo_case1"))
    HEADTRACK_MISSING() << test::data_dir_hint();
  test::TempDir tmp;
  const auto r = calibrate(*d / "calib" / "opencv_stereo_case1", tmp.path() / "calib.yml");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  EXPECT_LT(load_calibration(tmp.path() / "calib.yml").quality.rms_px, 0.5);
}

// The held-out goal through the CLI: calib.yml made by `calibrate stereo` from 12 of the 13
// pairs (links in a temporary folder), the 13th triangulated with it.
TEST(CalibrateCliData, HeldOutPairThroughTheWrittenCalibYml) {
  const auto d = test::data_dir();
  if (!d || !fs::is_directory(*d / "calib" / "opencv_stereo_case1"))
    HEADTRACK_MISSING() << test::data_dir_hint();
  const fs::path src = *d / "calib" / "opencv_stereo_case1";
  test::TempDir tmp;
  const fs::path train = tmp.path() / "train", held = tmp.path() / "held";
  fs::create_directories(train);
  fs::create_directories(held);
  for (const auto& p : find_image_pairs(src)) {
    const fs::path& to = p.name == "05" ? held : train;
    fs::create_symlink(p.left, to / p.left.filename());
    fs::create_symlink(p.right, to / p.right.filename());
  }
  const auto r = calibrate(train, tmp.path() / "calib.yml");
  ASSERT_EQ(r.status, 0) << r.output;
  const StereoCalibration c = load_calibration(tmp.path() / "calib.yml");
  EXPECT_EQ(c.quality.view_names.size(), 12u);
  const StereoViews v = detect_views(find_image_pairs(held), {9, 6});
  ASSERT_EQ(v.views.size(), 1u);
  const BoardCheck k = check_view(c, rectify(c), v.views[0], Board{{9, 6}, 25.0});
  std::printf("held out 05 through calib.yml: mean square %.4f mm (error %.3f%%), worst %.2f%%\n",
              k.mean_square, 100 * k.mean_error, 100 * k.worst_error);
  EXPECT_LT(std::abs(k.mean_error), 0.01);
}

}  // namespace
}  // namespace headtrack::calib
