// Chessboard calibration against third-party ground truth (../shared/data/calib, SOURCES.md):
// OpenCV's stereo sample pairs, Bouguet's toolbox result on measured points, OpenCV's reference corners.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/chessboard.hpp"
#include "calib/stereo_calibration.hpp"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"
#include "synthetic_board.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

std::optional<fs::path> calib_data(const char* name) {
  const auto d = test::data_dir();
  if (!d || !fs::is_directory(*d / "calib" / name)) return std::nullopt;
  return *d / "calib" / name;
}

const Board kCase1Board{{9, 6}, 25.0};  // 9x6 inner corners; the square size only sets the unit

TEST(Chessboard, FindsTheThirteenPairsOfTheOpenCvSample) {
  const auto dir = calib_data("opencv_stereo_case1");
  if (!dir) HEADTRACK_MISSING() << test::data_dir_hint();
  const auto pairs = find_image_pairs(*dir);
  ASSERT_EQ(pairs.size(), 13u);  // pair 10 is missing upstream
  EXPECT_EQ(pairs.front().name, "01");
  EXPECT_EQ(pairs.front().left.filename(), "left01.png");
  EXPECT_EQ(pairs.front().right.filename(), "right01.png");
  EXPECT_EQ(pairs.back().name, "14");
}

// One detection of all pairs, shared by the tests below (detection is the slow part).
const StereoViews& case1_views() {
  static const StereoViews views = [] {
    return detect_views(find_image_pairs(*calib_data("opencv_stereo_case1")), kCase1Board.inner_corners);
  }();
  return views;
}

TEST(Chessboard, StereoRmsOnTheOpenCvSampleIsBelowHalfAPixel) {
  if (!calib_data("opencv_stereo_case1")) HEADTRACK_MISSING() << test::data_dir_hint();
  const StereoViews& views = case1_views();
  EXPECT_EQ(views.image_size, cv::Size(640, 480));
  for (const auto& s : views.skipped) std::printf("skipped %s\n", s.c_str());
  EXPECT_GE(views.views.size(), 12u);
  const StereoCalibration c = calibrate_stereo(views, kCase1Board);
  std::printf("stereo RMS %.4f px (left alone %.4f, right alone %.4f), %zu views\n", c.quality.rms_px,
              c.quality.left_rms_px, c.quality.right_rms_px, c.quality.view_names.size());
  for (int i = 0; i < c.quality.per_view_errors.rows; ++i) {
    std::printf("  view %s: left %.4f right %.4f\n", c.quality.view_names[static_cast<size_t>(i)].c_str(),
                c.quality.per_view_errors.at<double>(i, 0), c.quality.per_view_errors.at<double>(i, 1));
  }
  std::printf("T = [%.3f %.3f %.3f] mm, f1 = %.2f px\n", c.T.at<double>(0), c.T.at<double>(1),
              c.T.at<double>(2), c.K1.at<double>(0, 0));
  EXPECT_LT(c.quality.rms_px, 0.5);
  EXPECT_EQ(c.quality.per_view_errors.rows, static_cast<int>(views.views.size()));
  // The sample's own left-camera result (left_intrinsics.yml: fx = 535.9, one focal length fitted):
  // a sanity check that the fit is the same camera, not a goal.
  EXPECT_NEAR(c.K1.at<double>(0, 0), 535.9, 0.03 * 535.9);
}

// Holds each pair out in turn, calibrates on the rest, triangulates the held-out pair's corners:
// adjacent corners must lie one square apart.
TEST(Chessboard, HeldOutPairTriangulatesToTheBoardGeometry) {
  if (!calib_data("opencv_stereo_case1")) HEADTRACK_MISSING() << test::data_dir_hint();
  const StereoViews& all = case1_views();
  ASSERT_GE(all.views.size(), 3u);
  // Three held-out views spread over the set keep the test short; each gets its own calibration.
  for (size_t held : {size_t{0}, all.views.size() / 2, all.views.size() - 1}) {
    StereoViews rest = all;
    rest.views.erase(rest.views.begin() + static_cast<std::ptrdiff_t>(held));
    const StereoCalibration c = calibrate_stereo(rest, kCase1Board);
    const Rectification r = rectify(c);
    const StereoView& v = all.views[held];
    const BoardCheck k = check_view(c, r, v, kCase1Board);
    std::printf(
        "held out %s: %d adjacent distances, mean %.4f mm (square %.1f, error %.3f%%), worst %.2f%%, "
        "rectified row difference %.3f px, depth %.0f mm\n",
        v.name.c_str(), k.distances, k.mean_square, kCase1Board.square, 100 * k.mean_error,
        100 * k.worst_error, k.row_diff_px, k.depth);
    EXPECT_EQ(k.distances, 8 * 6 + 9 * 5);
    EXPECT_LT(k.row_diff_px, 0.5);
    const double mean = k.mean_square, worst = k.worst_error;
    EXPECT_NEAR(mean, kCase1Board.square, 0.01 * kCase1Board.square) << "held out " << v.name;
    // Single distances carry the corner noise magnified by depth; they stay within a few percent.
    EXPECT_LT(worst, 0.05) << "held out " << v.name;
  }
}

// calib1.dat (OpenCV test data): "width height", "cols rows", "views", then per view cols*rows object
// points (X Y Z, cm), then per view cols*rows image points (u v); Bouguet's results follow.
struct BouguetData {
  cv::Size image_size, grid;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
};

BouguetData read_bouguet(const fs::path& file) {
  std::ifstream in(file);
  BouguetData b;
  int views = 0;
  in >> b.image_size.width >> b.image_size.height >> b.grid.width >> b.grid.height >> views;
  const int n = b.grid.area();
  b.object.resize(static_cast<size_t>(views));
  b.image.resize(static_cast<size_t>(views));
  for (auto& v : b.object) {
    for (int i = 0; i < n; ++i) {
      cv::Point3f p;
      in >> p.x >> p.y >> p.z;
      v.push_back(p);
    }
  }
  for (auto& v : b.image) {
    for (int i = 0; i < n; ++i) {
      cv::Point2f p;
      in >> p.x >> p.y;
      v.push_back(p);
    }
  }
  if (!in) throw std::runtime_error("cannot parse " + file.string());
  return b;
}

TEST(Chessboard, IntrinsicsMatchBouguetsToolbox) {
  const auto dir = calib_data("calib1_bouguet");
  if (!dir) HEADTRACK_MISSING() << test::data_dir_hint();
  const BouguetData b = read_bouguet(*dir / "calib1.dat");
  ASSERT_EQ(b.image_size, cv::Size(640, 480));
  ASSERT_EQ(b.object.size(), 7u);
  ASSERT_EQ(b.object[0].size(), 35u);
  // Bouguet's model: k1 k2 p1 p2, no k3.
  const CameraFit fit = calibrate_camera(b.object, b.image, b.image_size, cv::CALIB_FIX_K3);
  const double fx = fit.K.at<double>(0, 0), fy = fit.K.at<double>(1, 1);
  std::printf("fc = [%.4f %.4f] (Bouguet 809.9479 806.5596), cc = [%.4f %.4f] (361.9961 214.3951)\n", fx, fy,
              fit.K.at<double>(0, 2), fit.K.at<double>(1, 2));
  std::printf("kc = [%.5f %.5f %.5f %.5f] (-0.12821 -0.39441 -0.00435 -0.00732), RMS %.4f px\n",
              fit.D.at<double>(0), fit.D.at<double>(1), fit.D.at<double>(2), fit.D.at<double>(3), fit.rms_px);
  // The same points and the same model as Bouguet's toolbox: the same estimate, to the digits it printed
  // (the tolerances are a few units of its last digit).
  EXPECT_NEAR(fx, 809.9479, 0.01);
  EXPECT_NEAR(fy, 806.5596, 0.01);
  EXPECT_NEAR(fit.K.at<double>(0, 2), 361.9961, 0.01);
  EXPECT_NEAR(fit.K.at<double>(1, 2), 214.3951, 0.01);
  // The distortion too (it was only printed before).
  EXPECT_NEAR(fit.D.at<double>(0), -0.12821, 5e-5);
  EXPECT_NEAR(fit.D.at<double>(1), -0.39441, 5e-4);
  EXPECT_NEAR(fit.D.at<double>(2), -0.00435, 5e-5);
  EXPECT_NEAR(fit.D.at<double>(3), -0.00732, 5e-5);
  EXPECT_EQ(fit.D.at<double>(4), 0.0) << "k3 fixed, as Bouguet's model has none";
  // Its pixel error is the standard deviation in x and y: together our RMS.
  EXPECT_NEAR(fit.rms_px, std::hypot(0.10179, 0.09492), 0.002);
}

// `pairs` chessboard pairs rendered through `rig` and their corners found (the pairs it skipped printed).
StereoViews rendered_views(const test::SyntheticRig& rig, int pairs) {
  test::TempDir dir;
  rig.write_pairs(dir.path(), pairs);
  StereoViews views = detect_views(find_image_pairs(dir.path()), rig.inner_corners);
  for (const auto& s : views.skipped) std::printf("skipped %s\n", s.c_str());
  return views;
}

// How far apart two models of one camera move its pixels when they undistort them (each to the pixels
// of its own camera matrix), in pixels: at most and on average over a grid of the pixels inside `seen`
// (the hull of the corners the calibration saw: outside it the model is extrapolated). A shift common to
// all pixels (a principal point a fraction of a pixel off) is part of the pose, not the distortion: the
// fields are compared after their mean difference is taken out.
std::pair<double, double> distortion_error_px(const cv::Mat& K_true, const cv::Mat& D_true, const cv::Mat& K,
                                              const cv::Mat& D, cv::Size size,
                                              const std::vector<cv::Point2f>& seen) {
  std::vector<cv::Point2f> pixels, a, b;
  for (int y = 0; y < size.height; y += 4)
    for (int x = 0; x < size.width; x += 4) {
      const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
      if (cv::pointPolygonTest(seen, p, false) >= 0) pixels.push_back(p);
    }
  const cv::TermCriteria exact(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-10);
  cv::undistortPoints(pixels, a, K_true, D_true, cv::noArray(), K_true, exact);
  cv::undistortPoints(pixels, b, K, D, cv::noArray(), K, exact);
  cv::Point2d shift(0, 0);
  for (size_t i = 0; i < a.size(); ++i) shift += cv::Point2d(b[i] - a[i]);
  shift /= static_cast<double>(a.size());
  double worst = 0, sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double e = cv::norm(cv::Point2d(b[i] - a[i]) - shift);
    worst = std::max(worst, e);
    sum += e;
  }
  return {worst, sum / static_cast<double>(a.size())};
}

// A rig with lens distortion: the calibration recovers each camera's distortion, checked as where it moves
// the pixels inside the area the boards covered, where leaving the distortion out is off by pixels.
TEST(Chessboard, RecoversASyntheticRigsDistortion) {
  const test::SyntheticRig rig = test::SyntheticRig::with_distortion();
  const StereoViews views = rendered_views(rig, 14);
  ASSERT_GE(views.views.size(), 12u);
  const StereoCalibration c = calibrate_stereo(views, Board{rig.inner_corners, rig.square});
  const cv::Mat none = cv::Mat::zeros(1, 5, CV_64F);
  for (int cam = 0; cam < 2; ++cam) {
    std::vector<cv::Point2f> corners, seen;
    for (const auto& v : views.views)
      for (const auto& p : cam == 0 ? v.left : v.right) corners.push_back(p);
    cv::convexHull(corners, seen);
    const cv::Mat& Kt = cam == 0 ? rig.truth.K1 : rig.truth.K2;
    const cv::Mat& Dt = cam == 0 ? rig.truth.D1 : rig.truth.D2;
    const cv::Mat& K = cam == 0 ? c.K1 : c.K2;
    const cv::Mat& D = cam == 0 ? c.D1 : c.D2;
    const auto [worst, mean] = distortion_error_px(Kt, Dt, K, D, rig.image_size, seen);
    const auto [worst_none, mean_none] = distortion_error_px(Kt, Dt, Kt, none, rig.image_size, seen);
    std::printf(
        "camera %d: k1 %.4f (true %.4f), k2 %.4f (%.4f), p1 %.5f (%.5f), p2 %.5f (%.5f), k3 %.4f; "
        "undistortion "
        "off by %.3f px at most, %.3f px on average where the boards were (the distortion left out: %.2f, "
        "%.2f)\n",
        cam + 1, D.at<double>(0), Dt.at<double>(0), D.at<double>(1), Dt.at<double>(1), D.at<double>(2),
        Dt.at<double>(2), D.at<double>(3), Dt.at<double>(3), D.at<double>(4), worst, mean, worst_none,
        mean_none);
    EXPECT_GT(worst_none, 2.0) << "the rig's distortion is large enough to matter";
    // Measured (noise-free boards): at most 0.058 / 0.028 px, on average 0.019 / 0.009 px.
    EXPECT_LT(worst, 0.1) << "camera " << cam + 1;
    EXPECT_LT(mean, 0.04) << "camera " << cam + 1;
    EXPECT_NEAR(D.at<double>(0), Dt.at<double>(0), 0.005) << "k1 of camera " << cam + 1;
  }
  EXPECT_LT(c.quality.rms_px, 0.3);
  EXPECT_LT(cv::norm(c.T - rig.truth.T), 0.02 * cv::norm(rig.truth.T));
}

// chess_cornersN.dat: OpenCV FileStorage with isFound and corners (cols x rows of 2f).
TEST(Chessboard, CornersMatchOpenCvsReferenceCorners) {
  const auto dir = calib_data("chess_corners");
  if (!dir) HEADTRACK_MISSING() << test::data_dir_hint();
  int compared = 0;
  for (int i = 1; i <= 9; ++i) {
    const fs::path img = *dir / ("chess" + std::to_string(i) + ".png");
    cv::FileStorage ref((*dir / ("chess_corners" + std::to_string(i) + ".dat")).string(),
                        cv::FileStorage::READ);
    ASSERT_TRUE(ref.isOpened());
    cv::Mat expected;
    ref["corners"] >> expected;
    const int found_ref = static_cast<int>(ref["isFound"]);
    const cv::Size pattern = expected.size();  // as OpenCV's own test reads it
    std::vector<cv::Point2f> corners;
    const bool found = find_corners(read_gray(img), pattern, corners);
    EXPECT_EQ(found, found_ref != 0) << img;
    if (!found || found_ref == 0) continue;
    const cv::Mat ref_pts = expected.reshape(2, static_cast<int>(expected.total()));
    ASSERT_EQ(static_cast<size_t>(ref_pts.rows), corners.size());
    // A board that looks the same turned half round may be found from either end (OpenCV's own test
    // accepts both orders): compare with the order that fits.
    double err = 1e9, worst = 0;
    for (bool reversed : {false, true}) {
      double sum = 0, w = 0;
      for (size_t k = 0; k < corners.size(); ++k) {
        const size_t j = reversed ? corners.size() - 1 - k : k;
        const double d = cv::norm(corners[k] - ref_pts.at<cv::Point2f>(static_cast<int>(j)));
        sum += d;
        w = std::max(w, d);
      }
      if (sum < err) {
        err = sum;
        worst = w;
      }
    }
    err /= static_cast<double>(corners.size());
    std::printf("chess%d.png: %dx%d, mean distance to the reference %.3f px, worst %.3f px\n", i,
                pattern.width, pattern.height, err, worst);
    // OpenCV's own test accepts up to 2 px; we are well inside (0.01 to 0.4 px mean on these).
    EXPECT_LT(err, 0.5) << img;
    ++compared;
  }
  EXPECT_GT(compared, 0);
}

TEST(Chessboard, TooFewViewsIsAnErrorListingTheSkippedOnes) {
  StereoViews views;
  views.image_size = {640, 480};
  views.views.resize(2);
  views.skipped = {"07: board 9x6 not found in left07.png"};
  try {
    calibrate_stereo(views, kCase1Board, 5);
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 usable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("left07.png"), std::string::npos) << e.what();
  }
}

TEST(Chessboard, PairDiscoveryErrorsNameTheFolderOrFile) {
  test::TempDir dir;
  EXPECT_THROW(find_image_pairs(dir.path() / "nope"), io::InputError);
  try {
    find_image_pairs(dir.path());
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no image pairs"), std::string::npos);
  }
  cv::imwrite((dir.path() / "left01.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
  try {
    find_image_pairs(dir.path());
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("right01.png"), std::string::npos) << e.what();
  }
  cv::imwrite((dir.path() / "right01.png").string(), cv::Mat(12, 10, CV_8UC1, cv::Scalar(0)));
  const auto pairs = find_image_pairs(dir.path());
  ASSERT_EQ(pairs.size(), 1u);
  try {
    detect_views(pairs, {9, 6});
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("left01.png is 10x10 but"), std::string::npos) << e.what();
  }
  std::ofstream(dir.path() / "right01.png") << "not a png";
  try {
    detect_views(pairs, {9, 6});
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("right01.png: cannot decode the image"), std::string::npos)
        << e.what();
  }
}

TEST(Chessboard, ABoardNotFoundIsSkippedAndReported) {
  test::TempDir dir;
  cv::imwrite((dir.path() / "left_a.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(128)));
  cv::imwrite((dir.path() / "right_a.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(128)));
  const StereoViews v = detect_views(find_image_pairs(dir.path()), {9, 6});
  EXPECT_TRUE(v.views.empty());
  ASSERT_EQ(v.skipped.size(), 1u);
  EXPECT_EQ(v.skipped[0], "a: board 9x6 not found in left_a.png and right_a.png");
}

// A rig rendered with exact geometry: the calibration must find its baseline and focal lengths.
TEST(Chessboard, RecoversASyntheticRig) {
  const test::SyntheticRig rig;
  const StereoViews views = rendered_views(rig, 10);
  ASSERT_GE(views.views.size(), 8u);
  const StereoCalibration c = calibrate_stereo(views, Board{rig.inner_corners, rig.square});
  std::printf("synthetic rig: RMS %.4f px, |T| %.3f mm (true %.3f), f1 %.2f (true 600), f2 %.2f (true 610)\n",
              c.quality.rms_px, cv::norm(c.T), cv::norm(rig.truth.T), c.K1.at<double>(0, 0),
              c.K2.at<double>(0, 0));
  EXPECT_LT(c.quality.rms_px, 0.3);
  EXPECT_NEAR(cv::norm(c.T), cv::norm(rig.truth.T), 0.01 * cv::norm(rig.truth.T));
  EXPECT_LT(cv::norm(c.T - rig.truth.T), 0.02 * cv::norm(rig.truth.T));
  EXPECT_NEAR(c.K1.at<double>(0, 0), 600, 6);
  EXPECT_NEAR(c.K2.at<double>(1, 1), 610, 6);
  cv::Mat dR = c.R * rig.truth.R.t(), rv;
  cv::Rodrigues(dR, rv);
  EXPECT_LT(cv::norm(rv), 0.005);  // rad
}

TEST(Chessboard, PairsFromLeftAndRightSubfolders) {
  test::TempDir dir;
  fs::create_directories(dir.path() / "left");
  fs::create_directories(dir.path() / "right");
  const cv::Mat grey(8, 8, CV_8UC1, cv::Scalar(128));
  for (const char* n : {"000000.png", "000001.png"}) {
    cv::imwrite((dir.path() / "left" / n).string(), grey);
    cv::imwrite((dir.path() / "right" / n).string(), grey);
  }
  const auto pairs = find_image_pairs(dir.path());
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1].name, "000001");
  EXPECT_EQ(pairs[1].right, dir.path() / "right" / "000001.png");
  fs::remove(dir.path() / "left" / "000000.png");
  EXPECT_THROW(find_image_pairs(dir.path()), io::InputError);
}

}  // namespace
}  // namespace headtrack::calib
