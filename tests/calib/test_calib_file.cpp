// calib.yml: round trip, rectification of a known rig, and every way a file can be wrong.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/calib3d.hpp>

#include "calib/stereo_calibration.hpp"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

// A rig like the thesis's: 320x240, 300 mm baseline, slight distortion and a small rotation.
StereoCalibration example_rig() {
  StereoCalibration c;
  c.image_size = {320, 240};
  c.K1 = (cv::Mat_<double>(3, 3) << 520, 0, 161.5, 0, 518, 119.0, 0, 0, 1);
  c.K2 = (cv::Mat_<double>(3, 3) << 515, 0, 158.0, 0, 514, 121.5, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.1, 0.05, 0.001, -0.0005, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.12, 0.07, -0.001, 0.0002, 0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -300, 2, 1);
  return c;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// The message of the InputError that loading `p` throws (fails the test if none is thrown).
std::string load_error(const fs::path& p) {
  try {
    load_calibration(p);
  } catch (const io::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error loading " << p;
  return {};
}

TEST(CalibFile, RoundTripKeepsEveryValueAndTheQualityFields) {
  test::TempDir dir;
  StereoCalibration c = example_rig();
  c.quality.rms_px = 0.31;
  c.quality.left_rms_px = 0.2;
  c.quality.right_rms_px = 0.25;
  c.quality.view_names = {"01", "02"};
  c.quality.per_view_errors = (cv::Mat_<double>(2, 2) << 0.1, 0.2, 0.3, 0.4);
  c.quality.skipped = {"03: board 9x6 not found in left03.png"};
  const fs::path file = dir.path() / "calib.yml";
  save_calibration(c, file);
  const StereoCalibration back = load_calibration(file);
  EXPECT_EQ(back.image_size, c.image_size);
  for (auto [a, b] : {std::pair{&back.K1, &c.K1},
                      {&back.K2, &c.K2},
                      {&back.D1, &c.D1},
                      {&back.D2, &c.D2},
                      {&back.R, &c.R},
                      {&back.T, &c.T}}) {
    ASSERT_EQ(a->size(), b->size());
    EXPECT_EQ(a->type(), CV_64F);
    EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0);  // written with full precision
  }
  EXPECT_DOUBLE_EQ(back.quality.rms_px, 0.31);
  EXPECT_DOUBLE_EQ(back.quality.right_rms_px, 0.25);
  EXPECT_EQ(back.quality.view_names, c.quality.view_names);
  EXPECT_EQ(cv::norm(back.quality.per_view_errors, c.quality.per_view_errors, cv::NORM_INF), 0.0);
  EXPECT_EQ(back.quality.skipped, c.quality.skipped);
  // Nothing but calib.yml is left in the folder (the temporary file was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(CalibFile, ACalibrationWithoutQualityLoadsWithoutIt) {
  test::TempDir dir;
  save_calibration(example_rig(), dir.path() / "calib.yml");
  const std::string text = slurp(dir.path() / "calib.yml");
  EXPECT_EQ(text.find("rms"), std::string::npos);
  EXPECT_LT(load_calibration(dir.path() / "calib.yml").quality.rms_px, 0);
}

TEST(CalibFile, RectificationMakesEpipolarLinesRowsAndRecoversDepth) {
  const StereoCalibration c = example_rig();
  const Rectification r = rectify(c);
  EXPECT_NEAR(r.baseline, cv::norm(c.T), 1e-9);
  EXPECT_EQ(r.map1x.type(), CV_16SC2);
  EXPECT_EQ(r.map1y.type(), CV_16UC1);
  EXPECT_EQ(r.map2x.size(), c.image_size);
  // A point 1.5 m ahead: project it into both real cameras, rectify both image points; they must lie on
  // one row, and Q must give back its depth.
  const cv::Point3d X(50, -30, 1500);
  std::vector<cv::Point2d> pl, pr;
  cv::Mat rvec;
  cv::Rodrigues(c.R, rvec);
  cv::projectPoints(std::vector<cv::Point3d>{X}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), c.K1, c.D1, pl);
  cv::projectPoints(std::vector<cv::Point3d>{X}, rvec, c.T, c.K2, c.D2, pr);
  std::vector<cv::Point2d> ul, ur;
  cv::undistortPoints(pl, ul, c.K1, c.D1, r.R1, r.P1);
  cv::undistortPoints(pr, ur, c.K2, c.D2, r.R2, r.P2);
  EXPECT_NEAR(ul[0].y, ur[0].y, 1e-3);
  const double d = ul[0].x - ur[0].x;
  cv::Mat h = r.Q * (cv::Mat_<double>(4, 1) << ul[0].x, ul[0].y, d, 1);
  const double z = h.at<double>(2) / h.at<double>(3);
  // Depth in the rectified frame equals the original depth up to the small rotation R1.
  cv::Mat Xr = r.R1 * (cv::Mat_<double>(3, 1) << X.x, X.y, X.z);
  EXPECT_NEAR(z, Xr.at<double>(2), 1e-3 * Xr.at<double>(2));
}

TEST(CalibFile, MissingOrUnreadableFilesAreNamed) {
  test::TempDir dir;
  const fs::path missing = dir.path() / "nope.yml";
  EXPECT_NE(load_error(missing).find(missing.string()), std::string::npos);
  EXPECT_NE(load_error(missing).find("no such"), std::string::npos);
  const fs::path garbage = dir.path() / "garbage.yml";
  write_text(garbage, "%YAML:1.0\n---\nK1: [1, 2\n  : : ]]\n");
  const std::string e = load_error(garbage);
  EXPECT_NE(e.find(garbage.string()), std::string::npos) << e;
  EXPECT_NE(load_error(dir.path()).find("folder"), std::string::npos);
}

// Writes a valid calib.yml, then replaces the text of one field.
class CorruptCalib : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = dir_.path() / "calib.yml";
    save_calibration(example_rig(), file_);
    text_ = slurp(file_);
  }
  // Cuts the field `name` (from its line to the next top-level field) and puts `replacement` there.
  std::string with_field(const std::string& name, const std::string& replacement) const {
    const size_t at = text_.find("\n" + name + ":");
    EXPECT_NE(at, std::string::npos) << name;
    size_t end = at + 1;
    do {
      end = text_.find('\n', end + 1);
    } while (end != std::string::npos && end + 1 < text_.size() && text_[end + 1] == ' ');
    return text_.substr(0, at + 1) + replacement + (end == std::string::npos ? "" : text_.substr(end));
  }
  std::string error_with(const std::string& name, const std::string& replacement) {
    write_text(file_, with_field(name, replacement));
    return load_error(file_);
  }
  test::TempDir dir_;
  fs::path file_;
  std::string text_;
};

TEST_F(CorruptCalib, MissingMatrix) {
  const std::string e = error_with("K2", "");
  EXPECT_NE(e.find(file_.string()), std::string::npos) << e;
  EXPECT_NE(e.find("missing 'K2'"), std::string::npos) << e;
}

TEST_F(CorruptCalib, WrongShapes) {
  EXPECT_NE(
      error_with("R", "R: !!opencv-matrix\n   rows: 2\n   cols: 3\n   dt: d\n   data: [1, 0, 0, 0, 1, 0]")
          .find("R is 2x3, expected 3x3"),
      std::string::npos);
  EXPECT_NE(error_with("D1", "D1: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [0, 0, 0]")
                .find("D1 is 1x3"),
            std::string::npos);
  EXPECT_NE(error_with("T", "T: !!opencv-matrix\n   rows: 2\n   cols: 1\n   dt: d\n   data: [1, 0]")
                .find("T is 2x1"),
            std::string::npos);
  EXPECT_NE(error_with("K1", "K1: 5").find("K1 is not a matrix"), std::string::npos);
}

TEST_F(CorruptCalib, BadValues) {
  EXPECT_NE(
      error_with("R",
                 "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [1, 0, 0, 0, 2, 0, 0, 0, 1]")
          .find("not a rotation"),
      std::string::npos);
  EXPECT_NE(
      error_with(
          "K1",
          "K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [0, 0, 1, 0, 500, 1, 0, 0, 1]")
          .find("focal length"),
      std::string::npos);
  EXPECT_NE(error_with("T", "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [0, 0, 0]")
                .find("T is zero"),
            std::string::npos);
  EXPECT_NE(error_with("image_size", "image_size: [320]").find("image_size must be"), std::string::npos);
  EXPECT_NE(error_with("image_size", "").find("missing 'image_size'"), std::string::npos);
  EXPECT_NE(error_with("image_size", "image_size: [0, 240]").find("not a positive size"), std::string::npos);
}

TEST(CalibFile, SaveRefusesWhatCouldNotBeReadBackAndLeavesTheOldFile) {
  test::TempDir dir;
  const fs::path file = dir.path() / "calib.yml";
  save_calibration(example_rig(), file);
  const std::string before = slurp(file);
  StereoCalibration bad = example_rig();
  bad.R = cv::Mat::eye(2, 2, CV_64F);
  EXPECT_THROW(save_calibration(bad, file), std::invalid_argument);
  EXPECT_EQ(slurp(file), before);
  EXPECT_THROW(save_calibration(example_rig(), dir.path() / "no-such-folder" / "calib.yml"),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(dir.path() / "no-such-folder"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace headtrack::calib
