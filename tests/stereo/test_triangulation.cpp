// Triangulation through Q against known geometry: a synthetic rectified rig (cv::stereoRectify of two
// parallel cameras) looking at a plane at a known depth; points projected into both images, their
// disparity triangulated back.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "stereo/stereo_matcher.hpp"
#include "stereo/triangulation.hpp"
#include "support/test_support.hpp"

namespace headtrack::stereo {
namespace {

// The simulator's kind of rig: 320 x 240, f = 400 px, baseline 120 mm, the right camera at +x.
constexpr double kF = 400, kCx = 159.5, kCy = 119.5, kB = 120;

struct Rig {
  cv::Mat K = (cv::Mat_<double>(3, 3) << kF, 0, kCx, 0, kF, kCy, 0, 0, 1);
  cv::Mat D = cv::Mat::zeros(1, 5, CV_64F);
  cv::Mat R = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat T = (cv::Mat_<double>(3, 1) << -kB, 0, 0);  // x_right_cam = R x_left_cam + T
  cv::Mat R1, R2, P1, P2, Q;
  Rig() {
    cv::stereoRectify(K, D, K, D, cv::Size(320, 240), R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
  }
};

cv::Point2d project(const cv::Mat& P, const cv::Point3d& X) {
  const cv::Matx34d p(P);
  const cv::Vec3d h = p * cv::Vec4d(X.x, X.y, X.z, 1);
  return {h[0] / h[2], h[1] / h[2]};
}

TEST(Triangulation, IdealQMatchesStereoRectify) {
  const Rig rig;
  const cv::Mat q = ideal_q(kF, kCx, kCy, kB);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR(q.at<double>(r, c), rig.Q.at<double>(r, c), 1e-9) << r << "," << c;
}

TEST(Triangulation, PlaneAtKnownDepthFromEitherImage) {
  const Rig rig;
  const Triangulator tri(rig.Q);
  std::mt19937_64 rng(test::seed());
  std::uniform_real_distribution<double> u(-300, 300), v(-200, 200);
  for (double z : {500.0, 1000.0, 1540.0, 2052.0}) {
    for (int i = 0; i < 50; ++i) {
      const cv::Point3d X(u(rng), v(rng), z);
      const cv::Point2d pl = project(rig.P1, X), pr = project(rig.P2, X);
      ASSERT_NEAR(pl.y, pr.y, 1e-9);  // rectified: the same row
      const double d = pl.x - pr.x;   // d = x_left - x_right
      ASSERT_NEAR(d, kB * kF / z, 1e-9);
      // Tracking the left image: the window's x is x_left. Tracking the right one: x_left = x_right + d.
      for (double x_left : {pl.x, pr.x + d}) {
        const auto P = tri.triangulate(x_left, pl.y, d);
        ASSERT_TRUE(P.has_value());
        EXPECT_NEAR(P->x, X.x, 1e-6);
        EXPECT_NEAR(P->y, X.y, 1e-6);
        EXPECT_NEAR(P->z, z, 1e-6);
      }
    }
    ASSERT_TRUE(tri.depth(kB * kF / z).has_value());
    EXPECT_NEAR(*tri.depth(kB * kF / z), z, 1e-9);
    ASSERT_TRUE(tri.disparity_at_depth(z).has_value());
    EXPECT_NEAR(*tri.disparity_at_depth(z), kB * kF / z, 1e-9);
  }
}

TEST(Triangulation, NoPointAtOrBeyondInfinity) {
  Match rejected;
  rejected.reject = Reject::Flat;
  EXPECT_FALSE(
      Triangulator(ideal_q(kF, kCx, kCy, kB)).triangulate(rejected, cv::Rect(0, 0, 48, 80)).has_value());
  const Triangulator tri(ideal_q(kF, kCx, kCy, kB));
  EXPECT_FALSE(tri.triangulate(100, 100, 0).has_value());
  EXPECT_FALSE(tri.triangulate(100, 100, -2).has_value());
  EXPECT_FALSE(tri.depth(0).has_value());
  EXPECT_FALSE(tri.disparity_at_depth(0).has_value());
  EXPECT_THROW(Triangulator(cv::Mat::eye(3, 3, CV_64F)), std::invalid_argument);
  EXPECT_THROW(ideal_q(0, 0, 0, 1), std::invalid_argument);
}

// End to end on images: a textured fronto-parallel plane at z rendered into both cameras of the rig
// (right(x) = left(x + d)), the face window matched in either image, triangulated: z comes back.
TEST(Triangulation, MatchedPlaneGivesItsDepth) {
  const Rig rig;
  const Triangulator tri(rig.Q);
  std::mt19937_64 rng(test::seed() + 7);
  std::uniform_real_distribution<double> f(-1.6, 1.6), ph(0, 6.283);
  double fx[16], fy[16], p[16];
  for (int i = 0; i < 16; ++i) fx[i] = f(rng), fy[i] = 0.5 * f(rng), p[i] = ph(rng);
  auto tex = [&](double x, double y) {
    double s = 0;
    for (int i = 0; i < 16; ++i) s += std::sin(fx[i] * x + fy[i] * y + p[i]);
    return cv::saturate_cast<uint8_t>(127.5 + 6.5 * s);
  };
  MatcherConfig cfg;
  cfg.max_window_width = 48;
  cfg.max_window_height = 80;
  cfg.max_disparity = 100;
  StereoMatcher matcher(cfg);
  for (double z : {600.0, 1000.0, 1540.0}) {
    const double d = kB * kF / z;
    cv::Mat left(240, 320, CV_8UC1), right(240, 320, CV_8UC1);
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x)
        left.at<uint8_t>(y, x) = tex(x, y), right.at<uint8_t>(y, x) = tex(x + d, y);
    for (Side side : {Side::kLeft, Side::kRight}) {
      const cv::Rect win = side == Side::kLeft ? cv::Rect(180, 80, 48, 80) : cv::Rect(60, 80, 48, 80);
      const Match m = matcher.match(left, right, side, win);
      ASSERT_TRUE(m.ok()) << to_string(m.reject);
      const auto P = tri.triangulate(m, win);
      ASSERT_TRUE(P.has_value());
      // The true centre of the window in the left image: tracked there, or d to the right of the
      // right image's window.
      const double cx = win.x + (win.width - 1) / 2.0 + (side == Side::kRight ? d : 0.0);
      const double cy = win.y + (win.height - 1) / 2.0;
      const char* name = side == Side::kLeft ? "left" : "right";
      // 0.05 px of disparity at z: dz = z^2 / (b f) * 0.05.
      EXPECT_NEAR(P->z, z, z * z / (kB * kF) * 0.05) << name;
      EXPECT_NEAR(P->x, (cx - kCx) * z / kF, 1.0) << name;
      EXPECT_NEAR(P->y, (cy - kCy) * z / kF, 1.0) << name;
    }
  }
}

}  // namespace
}  // namespace headtrack::stereo
