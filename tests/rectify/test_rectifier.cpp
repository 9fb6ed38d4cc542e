// Rectification: after the remap, corresponding chessboard corners of a calibrated pair lie on the
// same row. Synthetic: a rig with distortion and a slightly rotated right camera renders a board at
// known 3D places (exact ground truth). Real: the OpenCV stereo chessboard set, one pair held out of
// the calibration.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "calib/chessboard.hpp"
#include "calib/stereo_calibration.hpp"
#include "rectify/rectifier.hpp"
#include "support/test_support.hpp"

namespace headtrack::rectify {
namespace {

const cv::Size kSize(320, 240);
const cv::Size kInner(9, 6);
constexpr double kSquare = 25;  // mm

calib::StereoCalibration synthetic_rig() {
  calib::StereoCalibration c;
  c.image_size = kSize;
  c.K1 = (cv::Mat_<double>(3, 3) << 400, 0, 162, 0, 402, 118, 0, 0, 1);
  c.K2 = (cv::Mat_<double>(3, 3) << 405, 0, 157, 0, 404, 123, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.20, 0.08, 0.001, -0.0005, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.18, 0.05, -0.001, 0.0008, 0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.03, 0.015), c.R);  // a slightly toed-in, rolled right camera
  c.T = (cv::Mat_<double>(3, 1) << -120, 1.5, 2.0);
  return c;
}

struct Board3d {
  cv::Vec3d origin, ex, ey;  // the board's plane in the left camera's frame (ex, ey orthonormal)
  // A board centred at `centre`, turned by the rotation vector `rvec`.
  static Board3d at(const cv::Vec3d& centre, const cv::Vec3d& rvec) {
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    const cv::Vec3d ex(r(0, 0), r(1, 0), r(2, 0)), ey(r(0, 1), r(1, 1), r(2, 1));
    return {centre - ex * (5 * kSquare) - ey * (3.5 * kSquare), ex, ey};
  }
  cv::Vec3d corner(int i, int j) const {
    return origin + ex * (kSquare * (i + 1)) + ey * (kSquare * (j + 1));
  }
};

constexpr int kSub = 6;  // supersampling per axis: edges placed to 1/6 px, not quantized to 1/2

// One camera's viewing rays (world directions) for kSub x kSub samples per pixel, through the
// distortion model; the camera's rotation Rc is world to camera.
std::vector<cv::Vec3f> rays(const cv::Mat& K, const cv::Mat& D, const cv::Matx33d& Rc) {
  std::vector<cv::Point2f> px;
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x)
      for (int sy = 0; sy < kSub; ++sy)
        for (int sx = 0; sx < kSub; ++sx)
          px.emplace_back(static_cast<float>(x - 0.5 + (sx + 0.5) / kSub),
                          static_cast<float>(y - 0.5 + (sy + 0.5) / kSub));
  std::vector<cv::Point2f> norm;
  cv::undistortPoints(px, norm, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  std::vector<cv::Vec3f> out(norm.size());
  for (size_t i = 0; i < norm.size(); ++i) out[i] = cv::Vec3f(Rc.t() * cv::Vec3d(norm[i].x, norm[i].y, 1.0));
  return out;
}

// Renders the board (10 x 7 squares, white around it) as seen along `rays` from the camera centre C.
cv::Mat render(const Board3d& b, const std::vector<cv::Vec3f>& dirs, const cv::Vec3d& C) {
  const cv::Vec3d n = b.ex.cross(b.ey);
  cv::Mat img(kSize, CV_8UC1);
  size_t k = 0;
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x) {
      double sum = 0;
      for (int s = 0; s < kSub * kSub; ++s, ++k) {
        const cv::Vec3d dir(dirs[k]);
        const double t = n.dot(b.origin - C) / n.dot(dir);
        const cv::Vec3d p = C + dir * t - b.origin;
        const double u = p.dot(b.ex) / kSquare, v = p.dot(b.ey) / kSquare;
        const bool on_board = u >= 0 && u < 10 && v >= 0 && v < 7;
        const bool black =
            on_board && ((static_cast<int>(std::floor(u)) + static_cast<int>(std::floor(v))) % 2 == 0);
        sum += black ? 30 : 220;
      }
      img.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(sum / (kSub * kSub)));
    }
  return img;
}

// Index of the expected corner nearest to p.
size_t nearest(const std::vector<cv::Point2d>& expected, const cv::Point2f& p) {
  size_t best = 0;
  for (size_t i = 1; i < expected.size(); ++i)
    if (cv::norm(expected[i] - cv::Point2d(p)) < cv::norm(expected[best] - cv::Point2d(p))) best = i;
  return best;
}

TEST(Rectifier, SyntheticRigPutsCornersOnTheSameRow) {
  const calib::StereoCalibration rig = synthetic_rig();
  const calib::Rectification rect = calib::rectify(rig);
  const Rectifier left = Rectifier::left(rect), right = Rectifier::right(rect);
  const cv::Matx33d R(rig.R);
  const cv::Vec3d T(rig.T);
  const cv::Vec3d right_centre = -(R.t() * T);
  const cv::Matx33d R1(rect.R1);
  const cv::Matx34d P1(rect.P1), P2(rect.P2);
  const std::vector<cv::Vec3f> rays_l = rays(rig.K1, rig.D1, cv::Matx33d::eye()),
                               rays_r = rays(rig.K2, rig.D2, R);

  double worst_dy = 0, worst_raw_dy = 0, worst_left = 0, worst_right = 0;
  // Boards between the cameras (the right one is 120 mm to the right), level, turned and tilted.
  for (const Board3d& b :
       {Board3d::at({60, 0, 700}, {0, 0, 0}), Board3d::at({60, 10, 750}, {0.15, 0.3, 0.05}),
        Board3d::at({50, -15, 650}, {-0.1, -0.2, 0.2})}) {
    const cv::Mat raw_l = render(b, rays_l, cv::Vec3d(0, 0, 0));
    const cv::Mat raw_r = render(b, rays_r, right_centre);
    cv::Mat rect_l(kSize, CV_8UC1), rect_r;
    const uint8_t* buffer = rect_l.data;
    left.process(raw_l, rect_l);
    right.process(raw_r, rect_r);
    EXPECT_EQ(rect_l.data, buffer);  // written into the caller's buffer
    std::vector<cv::Point2f> cl, cr, raw_cl, raw_cr;
    ASSERT_TRUE(calib::find_corners(rect_l, kInner, cl));
    ASSERT_TRUE(calib::find_corners(rect_r, kInner, cr));
    ASSERT_TRUE(calib::find_corners(raw_l, kInner, raw_cl));
    ASSERT_TRUE(calib::find_corners(raw_r, kInner, raw_cr));
    // Where each corner must appear in the rectified images: P1 and P2 of the rectified left frame.
    std::vector<cv::Point2d> el, er;
    for (int j = 0; j < kInner.height; ++j)
      for (int i = 0; i < kInner.width; ++i) {
        const cv::Vec3d X = R1 * b.corner(i, j);
        const cv::Vec3d hl = P1 * cv::Vec4d(X[0], X[1], X[2], 1), hr = P2 * cv::Vec4d(X[0], X[1], X[2], 1);
        el.emplace_back(hl[0] / hl[2], hl[1] / hl[2]);
        er.emplace_back(hr[0] / hr[2], hr[1] / hr[2]);
      }
    std::vector<double> yl(el.size(), NAN), yr(er.size(), NAN);
    for (const auto& p : cl) {
      const size_t i = nearest(el, p);
      worst_left = std::max(worst_left, cv::norm(el[i] - cv::Point2d(p)));
      yl[i] = p.y;
    }
    for (const auto& p : cr) {
      const size_t i = nearest(er, p);
      worst_right = std::max(worst_right, cv::norm(er[i] - cv::Point2d(p)));
      yr[i] = p.y;
    }
    for (size_t i = 0; i < yl.size(); ++i) {
      ASSERT_FALSE(std::isnan(yl[i]) || std::isnan(yr[i])) << "corner " << i << " not found in both images";
      worst_dy = std::max(worst_dy, std::abs(yl[i] - yr[i]));
    }
    // The same corners before rectification are rows apart (what makes this test able to fail).
    for (size_t i = 0; i < raw_cl.size(); ++i) {
      worst_raw_dy = std::max(worst_raw_dy, static_cast<double>(std::abs(raw_cl[i].y - raw_cr[i].y)));
    }
  }
  std::printf(
      "[rectify] synthetic rig: worst row difference %.3f px rectified (raw %.1f px); corners vs "
      "projection: left %.3f px, right %.3f px\n",
      worst_dy, worst_raw_dy, worst_left, worst_right);
  EXPECT_LT(worst_dy, 0.3);
  EXPECT_LT(worst_left, 0.3);
  EXPECT_LT(worst_right, 0.3);
  EXPECT_GT(worst_raw_dy, 2.0);
}

TEST(Rectifier, RealChessboardPairHeldOutOfTheCalibration) {
  const auto dir = test::data_dir();
  if (!dir) HEADTRACK_MISSING() << test::data_dir_hint();
  const auto folder = *dir / "calib" / "opencv_stereo_case1";
  auto pairs = calib::find_image_pairs(folder);
  const auto held = std::find_if(pairs.begin(), pairs.end(), [](const auto& p) { return p.name == "05"; });
  ASSERT_NE(held, pairs.end()) << "pair 05 missing in " << folder;
  const calib::ImagePair test_pair = *held;
  pairs.erase(held);
  const calib::StereoViews views = calib::detect_views(pairs, kInner);
  const calib::StereoCalibration cal = calib::calibrate_stereo(views, calib::Board{kInner, 1.0});
  const calib::Rectification rect = calib::rectify(cal);
  const cv::Mat raw_l = calib::read_gray(test_pair.left), raw_r = calib::read_gray(test_pair.right);
  cv::Mat rl, rr;
  Rectifier::left(rect).process(raw_l, rl);
  Rectifier::right(rect).process(raw_r, rr);
  std::vector<cv::Point2f> cl, cr, raw_cl, raw_cr;
  ASSERT_TRUE(calib::find_corners(rl, kInner, cl));
  ASSERT_TRUE(calib::find_corners(rr, kInner, cr));
  ASSERT_TRUE(calib::find_corners(raw_l, kInner, raw_cl));
  ASSERT_TRUE(calib::find_corners(raw_r, kInner, raw_cr));
  ASSERT_EQ(cl.size(), cr.size());
  // Both views see the board from nearly the same side, so the detector orders them alike; check it:
  // the rectified left corner must be to the right of its right-image match (positive disparity).
  std::vector<double> dy, raw_dy;
  for (size_t i = 0; i < cl.size(); ++i) {
    EXPECT_GT(cl[i].x - cr[i].x, 0) << "corner " << i;
    dy.push_back(std::abs(cl[i].y - cr[i].y));
    raw_dy.push_back(std::abs(raw_cl[i].y - raw_cr[i].y));
  }
  std::sort(dy.begin(), dy.end());
  std::sort(raw_dy.begin(), raw_dy.end());
  std::printf(
      "[rectify] opencv_stereo_case1 pair 05 held out (calibration RMS %.3f px): row difference median "
      "%.3f px, worst %.3f px rectified; raw median %.2f px, worst %.2f px\n",
      cal.quality.rms_px, dy[dy.size() / 2], dy.back(), raw_dy[raw_dy.size() / 2], raw_dy.back());
  EXPECT_LT(dy[dy.size() / 2], 0.3);
  EXPECT_LT(dy.back(), 1.0);
}

// A measurement, not a check: one 320 x 240 remap, median of 200 runs.
TEST(Rectifier, PrintsTheTimeOfOneRemap) {
  const calib::Rectification rect = calib::rectify(synthetic_rig());
  const Rectifier r = Rectifier::left(rect);
  cv::Mat raw(kSize, CV_8UC1), out;
  cv::randu(raw, 0, 256);
  r.process(raw, out);
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    r.process(raw, out);
    t.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  std::printf("[rectify] 320x240 fixed-point remap (OpenCV threads %d): median %.1f us\n",
              cv::getNumThreads(), t[t.size() / 2]);
  EXPECT_EQ(out.size(), kSize);
}

TEST(Rectifier, RejectsWrongMapsAndImages) {
  EXPECT_THROW(Rectifier(cv::Mat(10, 10, CV_32FC2), cv::Mat(10, 10, CV_16UC1)), std::invalid_argument);
  EXPECT_THROW(Rectifier(cv::Mat(10, 10, CV_16SC2), cv::Mat(11, 10, CV_16UC1)), std::invalid_argument);
  const calib::StereoCalibration rig = synthetic_rig();
  const Rectifier r = Rectifier::from_camera(rig.K1, rig.D1, cv::Mat::eye(3, 3, CV_64F), rig.K1, kSize);
  EXPECT_EQ(r.size(), kSize);
  cv::Mat out;
  EXPECT_THROW(r.process(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), out), std::invalid_argument);
  EXPECT_THROW(r.process(cv::Mat(kSize, CV_8UC3, cv::Scalar(0)), out), std::invalid_argument);
  cv::Mat same(kSize, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(r.process(same, same), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::rectify
