// OpenCV users' calibrations, with OpenCV's own programs and data (Debian's opencv-doc): its
// samples/cpp/stereo_calib.cpp calibrates the chessboard pairs left01.jpg ... right14.jpg and writes
// intrinsics.yml / extrinsics.yml; headtrack imports them (calibrate import, or --calib I,E with the size
// from the frames) and agrees with its own `calibrate stereo` of the same pairs; headtrack's export is read
// by OpenCV's stereo_match sample.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "calib/stereo_calibration.hpp"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}
std::string H() {
  return q(test::headtrack_binary());
}

class OpencvCalibration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path data = fs::path(HEADTRACK_OPENCV_DOC) / "data";
    if (std::string(OPENCV_STEREO_CALIB).empty() || !fs::is_regular_file(data / "left01.jpg")) {
      skip_ = "opencv-doc's samples and chessboard pairs (" + std::string(HEADTRACK_OPENCV_DOC) +
              ") were not there when this build was configured: scripts/deps installs opencv-doc; then "
              "reconfigure (rm build/CMakeCache.txt; scripts/build)";
      return;
    }
    stereo_calib_ = OPENCV_STEREO_CALIB;
    stereo_match_ = OPENCV_STEREO_MATCH;
    dir_ = new test::TempDir();
    // The pairs stereo_calib.xml lists (13: pair 10 is missing upstream), linked into one folder for
    // `calibrate stereo`, and an image list with their absolute paths for OpenCV's sample.
    const fs::path pairs = dir_->path() / "pairs";
    fs::create_directories(pairs);
    std::ofstream list(dir_->path() / "list.xml");
    list << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<imagelist>\n";
    for (int i = 1; i <= 14; ++i) {
      char name[16];
      for (const char* side : {"left", "right"}) {
        std::snprintf(name, sizeof name, "%s%02d.jpg", side, i);
        if (!fs::is_regular_file(data / name)) continue;
        fs::create_symlink(data / name, pairs / name);
        list << "\"" << (data / name).string() << "\"\n";
      }
    }
    list << "</imagelist>\n</opencv_storage>\n";
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
  }
  static fs::path dir() { return dir_->path(); }

  static std::string skip_, stereo_calib_, stereo_match_;
  static test::TempDir* dir_;
};
std::string OpencvCalibration::skip_, OpencvCalibration::stereo_calib_, OpencvCalibration::stereo_match_;
test::TempDir* OpencvCalibration::dir_ = nullptr;

TEST_F(OpencvCalibration, ImportedAgreesWithOurOwnAndExportIsReadByStereoMatch) {
  // OpenCV's sample, as a user runs it (no windows: -nr), writes intrinsics.yml and extrinsics.yml here.
  auto r = test::run_command("cd " + q(dir()) + " && " + q(stereo_calib_) + " -w=9 -h=6 -s=1 -nr list.xml");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::is_regular_file(dir() / "intrinsics.yml")) << r.output;
  ASSERT_TRUE(fs::is_regular_file(dir() / "extrinsics.yml")) << r.output;

  // Without the image size the files are refused, naming what is missing; with it, imported.
  const std::string import = H() + " calibrate import --intrinsics " + q(dir() / "intrinsics.yml") +
                             " --extrinsics " + q(dir() / "extrinsics.yml");
  r = test::run_command(import + " --out " + q(dir() / "nosize.yml"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("no image size"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir() / "nosize.yml"));
  r = test::run_command(import + " --image-size 640x480 --out " + q(dir() / "imported.yml"));
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(H() + " calibrate stereo --pairs " + q(dir() / "pairs") +
                        " --board 9x6 --square 1 --out " + q(dir() / "ours.yml"));
  ASSERT_EQ(r.status, 0) << r.output;

  const StereoCalibration imported = load_calibration(dir() / "imported.yml");
  const StereoCalibration ours = load_calibration(dir() / "ours.yml");
  EXPECT_EQ(imported.image_size, cv::Size(640, 480));
  const double b_imported = cv::norm(imported.T), b_ours = cv::norm(ours.T);
  EXPECT_NEAR(b_imported / b_ours, 1.0, 0.01)
      << "baselines " << b_imported << " and " << b_ours << " squares";
  for (const auto& [a, b] : {std::pair{&imported.K1, &ours.K1}, std::pair{&imported.K2, &ours.K2}}) {
    EXPECT_NEAR(a->at<double>(0, 0) / b->at<double>(0, 0), 1.0, 0.01) << "focal lengths";
  }
  // The pair works wherever --calib does, the size from the frames (here a check against the boards).
  r = test::run_command(H() + " calibrate check --calib " + q(dir() / "intrinsics.yml") + "," +
                        q(dir() / "extrinsics.yml") + " --pairs " + q(dir() / "pairs") + " --square 1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("row diff px"), std::string::npos) << r.output;

  // Exported, OpenCV's stereo_match reads it (and rectifies and matches a pair with it).
  fs::create_directories(dir() / "exported");
  r = test::run_command(H() + " calibrate export --calib " + q(dir() / "ours.yml") + " --out-dir " +
                        q(dir() / "exported"));
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path data = fs::path(HEADTRACK_OPENCV_DOC) / "data";
  r = test::run_command(
      "cd " + q(dir()) + " && " + q(stereo_match_) + " " + q(data / "left01.jpg") + " " +
      q(data / "right01.jpg") + " --algorithm=bm --max-disparity=64 --blocksize=15 --no-display" +
      " -i=" + q(dir() / "exported" / "intrinsics.yml") + " -e=" + q(dir() / "exported" / "extrinsics.yml") +
      " -o=" + q(dir() / "disparity.png") + " -p=" + q(dir() / "cloud.yml"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(fs::file_size(dir() / "disparity.png"), 1000u) << r.output;
  // And the export reads back as the calibration it came from, number for number.
  const StereoCalibration back =
      load_opencv_calibration(dir() / "exported" / "intrinsics.yml", dir() / "exported" / "extrinsics.yml");
  EXPECT_EQ(back.image_size, ours.image_size);
  for (const auto& [a, b] :
       {std::pair{&back.K1, &ours.K1}, std::pair{&back.D1, &ours.D1}, std::pair{&back.K2, &ours.K2},
        std::pair{&back.D2, &ours.D2}, std::pair{&back.R, &ours.R}, std::pair{&back.T, &ours.T}})
    EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0);
  // A second export needs --force.
  r = test::run_command(H() + " calibrate export --calib " + q(dir() / "ours.yml") + " --out-dir " +
                        q(dir() / "exported"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("already exists"), std::string::npos) << r.output;
}

TEST_F(OpencvCalibration, OpencvNamesInPlaceOfOursGetAHint) {
  auto r = test::run_command("cd " + q(dir()) + " && " + q(stereo_calib_) + " -w=9 -h=6 -s=1 -nr list.xml");
  ASSERT_EQ(r.status, 0) << r.output;
  // intrinsics.yml given as a headtrack calibration: K1 is missing, and M1 is named as what it is.
  try {
    load_calibration(dir() / "intrinsics.yml", cv::Size(640, 480));
    ADD_FAILURE() << "intrinsics.yml was taken for a calib.yml";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("K1 is missing"), std::string::npos) << m;
    EXPECT_NE(m.find("--calib intrinsics.yml,extrinsics.yml"), std::string::npos) << m;
  }
  // The two files the other way round.
  try {
    load_calibration_spec((dir() / "extrinsics.yml").string() + "," + (dir() / "intrinsics.yml").string(),
                          cv::Size(640, 480));
    ADD_FAILURE() << "swapped files were accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the other way round"), std::string::npos) << e.what();
  }
  // The right way round, with the frames' size, the spec loads.
  const auto c = load_calibration_spec(
      (dir() / "intrinsics.yml").string() + "," + (dir() / "extrinsics.yml").string(), cv::Size(640, 480));
  EXPECT_EQ(c.image_size, cv::Size(640, 480));
  EXPECT_GT(cv::norm(c.T), 0.0);
}

}  // namespace
}  // namespace headtrack::calib
