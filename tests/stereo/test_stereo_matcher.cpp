// The stereo matcher on synthetic rectified pairs with exact sub-pixel disparities: a smooth random
// texture T sampled as left(x, y) = T(x, y) and right(x, y) = T(x + d, y), so the point seen at x in
// the right image is at x + d in the left one (d = x_left - x_right).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "stereo/stereo_matcher.hpp"
#include "support/test_support.hpp"

namespace headtrack::stereo {
namespace {

struct Wave {
  double fx, fy, phase, amp;
};

// A band-limited random texture: a sum of sinusoids (periods 3.5 px and up), values in [20, 235].
class Texture {
 public:
  explicit Texture(uint64_t seed, int waves = 24) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> f(-1.8, 1.8), ph(0, 2 * M_PI), a(0.5, 1.0);
    double total = 0;
    for (int i = 0; i < waves; ++i) {
      waves_.push_back({f(rng), f(rng) * 0.5, ph(rng), a(rng)});
      total += waves_.back().amp;
    }
    norm_ = 100.0 / total;
  }
  double operator()(double x, double y) const {
    double v = 0;
    for (const auto& w : waves_) v += w.amp * std::sin(w.fx * x + w.fy * y + w.phase);
    return 127.5 + v * norm_;
  }

 private:
  std::vector<Wave> waves_;
  double norm_ = 1;
};

cv::Mat render(const Texture& t, cv::Size size, double shift) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(t(x + shift, y));
  return img;
}

// An image whose pixel x shows T(x + shift + slope (x - centre)): against render(t, size, 0) a
// surface with disparity shift + slope (x - centre) at pixel x (positive offset: the right image of a
// pair whose left image is T, negative: the left image of a pair whose right image is T).
cv::Mat render_slanted(const Texture& t, cv::Size size, double shift, double slope, double centre) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(t(x + shift + slope * (x - centre), y));
  return img;
}

MatcherConfig config(Subpixel method = Subpixel::Equiangular) {
  MatcherConfig c;
  c.max_window_width = 48;
  c.max_window_height = 80;
  c.min_disparity = 0;
  c.max_disparity = 40;
  c.subpixel = method;
  return c;
}

const cv::Size kSize(320, 240);
const cv::Rect kWindow(140, 80, 48, 80);

TEST(StereoMatcher, RecoversSubpixelDisparityTrackingEitherImage) {
  const Texture tex(test::seed());
  const cv::Mat left = render(tex, kSize, 0);
  StereoMatcher matcher(config());
  double worst_left = 0, worst_right = 0;
  for (int k = 0; k <= 16; ++k) {
    const double d = 12 + k / 16.0;
    const cv::Mat right = render(tex, kSize, d);
    const Match l = matcher.match(left, right, Side::kLeft, kWindow);
    ASSERT_TRUE(l.ok()) << "d " << d << ": " << to_string(l.reject);
    worst_left = std::max(worst_left, std::abs(l.disparity - d));
    EXPECT_DOUBLE_EQ(l.x_left, kWindow.x);
    EXPECT_DOUBLE_EQ(l.x_right, kWindow.x - l.disparity);
    const Match r = matcher.match(left, right, Side::kRight, kWindow);
    ASSERT_TRUE(r.ok()) << "d " << d << ": " << to_string(r.reject);
    worst_right = std::max(worst_right, std::abs(r.disparity - d));
    EXPECT_DOUBLE_EQ(r.x_right, kWindow.x);
    EXPECT_DOUBLE_EQ(r.x_left, kWindow.x + r.disparity);
    EXPECT_GT(r.uniqueness, 0.3);
  }
  std::printf("[stereo] synthetic worst |err| over d = 12 .. 13 in 1/16 steps: left %.4f px, right %.4f px\n",
              worst_left, worst_right);
  EXPECT_LT(worst_left, 0.05);
  EXPECT_LT(worst_right, 0.05);
}

// The sub-pixel methods side by side (the choice of the default): the worst error over a sweep of
// fractional disparities. On SAD the equiangular fit must beat the parabola (which is made for
// smooth, SSD-like costs); the integer minimum is off by up to 0.5.
TEST(StereoMatcher, EquiangularRefinementHasLessPixelLockingThanParabola) {
  const Texture tex(test::seed() + 1);
  const cv::Mat left = render(tex, kSize, 0);
  std::vector<cv::Mat> rights;
  for (int k = 0; k <= 16; ++k) rights.push_back(render(tex, kSize, 20 + k / 16.0));
  double worst[3] = {0, 0, 0};
  const Subpixel methods[3] = {Subpixel::None, Subpixel::Parabola, Subpixel::Equiangular};
  for (int mi = 0; mi < 3; ++mi) {
    StereoMatcher matcher(config(methods[mi]));
    for (int k = 0; k <= 16; ++k) {
      const Match m = matcher.match(left, rights[k], Side::kLeft, kWindow);
      ASSERT_TRUE(m.ok());
      worst[mi] = std::max(worst[mi], std::abs(m.disparity - (20 + k / 16.0)));
    }
    std::printf("[stereo] synthetic sub-pixel %-12s worst |err| %.4f px\n", to_string(methods[mi]),
                worst[mi]);
  }
  EXPECT_NEAR(worst[0], 0.5, 0.01);
  EXPECT_LT(worst[2], worst[1]);
  EXPECT_LT(worst[2], 0.05);
}

TEST(StereoMatcher, PredictedRangeFindsTheSameMatchAndReportsItsEdges) {
  const Texture tex(test::seed() + 2);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 17.3);
  StereoMatcher matcher(config());
  const Match full = matcher.match(left, right, Side::kLeft, kWindow);
  ASSERT_TRUE(full.ok());
  const Match around = matcher.match_around(left, right, Side::kLeft, kWindow, 16.6, 3);
  ASSERT_TRUE(around.ok());
  EXPECT_EQ(around.searched_min, 14);
  EXPECT_EQ(around.searched_max, 20);
  EXPECT_DOUBLE_EQ(around.disparity, full.disparity);
  // A range that stops just short of the true minimum: the best candidate is at its edge.
  const Match short_range = matcher.match(left, right, Side::kLeft, kWindow, 13, 16);
  // (Usually the edge nearest the truth, 16; a random texture's cost curve can also fall to 13.)
  EXPECT_EQ(short_range.reject, Reject::RangeEdge);
  EXPECT_TRUE(short_range.integer_disparity == 16 || short_range.integer_disparity == 13)
      << short_range.integer_disparity;
}

TEST(StereoMatcher, RangeIsClippedToTheImage) {
  const Texture tex(test::seed() + 3);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 6.5);
  StereoMatcher matcher(config());
  // Left tracking near the left border: the right block at x - d must stay inside, so d <= x.
  const Match l = matcher.match(left, right, Side::kLeft, cv::Rect(10, 50, 48, 80));
  EXPECT_EQ(l.searched_max, 10);
  ASSERT_TRUE(l.ok()) << to_string(l.reject);
  EXPECT_NEAR(l.disparity, 6.5, 0.05);
  // Right tracking near the right border: the left block at x + d must stay inside.
  const cv::Rect r_win(kSize.width - 48 - 12, 50, 48, 80);
  const Match r = matcher.match(left, right, Side::kRight, r_win);
  EXPECT_EQ(r.searched_max, 12);
  ASSERT_TRUE(r.ok()) << to_string(r.reject);
  EXPECT_NEAR(r.disparity, 6.5, 0.05);
  // No candidate at all, and windows that leave the image.
  EXPECT_EQ(matcher.match(left, right, Side::kLeft, cv::Rect(0, 50, 48, 80), 5, 10).reject,
            Reject::OutsideImage);
  EXPECT_EQ(matcher.match(left, right, Side::kLeft, cv::Rect(-1, 50, 48, 80)).reject, Reject::OutsideImage);
  EXPECT_EQ(matcher.match(left, right, Side::kRight, cv::Rect(100, 200, 48, 80)).reject,
            Reject::OutsideImage);
}

TEST(StereoMatcher, RejectsFlatAndAmbiguousWindows) {
  StereoMatcher matcher(config());
  const cv::Mat flat(kSize, CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(matcher.match(flat, flat, Side::kLeft, kWindow).reject, Reject::Flat);
  // A texture repeating every 8 px horizontally: disparities 10, 18, 26, 34 fit equally well.
  cv::Mat stripes(kSize, CV_8UC1);
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x)
      stripes.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(128 + 90 * std::sin(2 * M_PI * x / 8.0 + 0.1 * y));
  cv::Mat shifted(kSize, CV_8UC1);
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x)
      shifted.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(128 + 90 * std::sin(2 * M_PI * (x + 10.0) / 8.0 + 0.1 * y));
  const Match m = matcher.match(stripes, shifted, Side::kLeft, kWindow);
  EXPECT_EQ(m.reject, Reject::Ambiguous);
  EXPECT_LT(m.uniqueness, 0.05);
  // Restricted to one period around the truth it is unique again.
  const Match near = matcher.match(stripes, shifted, Side::kLeft, kWindow, 7, 13);
  ASSERT_TRUE(near.ok()) << to_string(near.reject);
  EXPECT_NEAR(near.disparity, 10.0, 0.1);
}

TEST(StereoMatcher, ThesisConfidenceIsZeroForAPerfectMatch) {
  const Texture tex(test::seed() + 4);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 9);  // integer: the blocks are identical
  StereoMatcher matcher(config());
  const Match m = matcher.match(left, right, Side::kLeft, kWindow);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m.integer_disparity, 9);
  EXPECT_EQ(m.best_sad, 0u);
  EXPECT_DOUBLE_EQ(m.cost_percent, 0.0);
  // (The equiangular fit still moves it a little where the two slopes differ.)
  EXPECT_NEAR(m.disparity, 9.0, 0.02);
  // The cost curve is exposed: its minimum is at index 9 - searched_min.
  EXPECT_EQ(matcher.last_costs()[9 - m.searched_min], 0u);
}

TEST(StereoMatcher, EveryKernelLevelGivesTheSameMatch) {
  const Texture tex(test::seed() + 5);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 23.7);
  StereoMatcher reference(config(), kernels::table_for(kernels::CpuLevel::kScalar));
  StereoMatcher active(config(), kernels::active());
  for (Side side : {Side::kLeft, Side::kRight}) {
    const Match a = reference.match(left, right, side, kWindow);
    const Match b = active.match(left, right, side, kWindow);
    EXPECT_EQ(a.reject, b.reject);
    EXPECT_EQ(a.best_sad, b.best_sad);
    EXPECT_EQ(a.disparity, b.disparity);
  }
}

// The engine's pooled buffers may have padded rows: the same images as views into wider buffers give
// the same match.
TEST(StereoMatcher, PaddedStridesGiveTheSameMatch) {
  const Texture tex(test::seed() + 6);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 14.4);
  cv::Mat big_l(kSize.height + 3, kSize.width + 37, CV_8UC1, cv::Scalar(255));
  cv::Mat big_r(kSize.height + 5, kSize.width + 61, CV_8UC1, cv::Scalar(0));
  const cv::Mat roi_l = big_l(cv::Rect(5, 2, kSize.width, kSize.height));
  const cv::Mat roi_r = big_r(cv::Rect(11, 4, kSize.width, kSize.height));
  left.copyTo(roi_l);
  right.copyTo(roi_r);
  StereoMatcher matcher(config());
  for (Side side : {Side::kLeft, Side::kRight}) {
    const Match a = matcher.match(left, right, side, kWindow);
    const Match b = matcher.match(roi_l, roi_r, side, kWindow);
    ASSERT_TRUE(b.ok()) << to_string(b.reject);
    EXPECT_EQ(a.best_sad, b.best_sad);
    EXPECT_EQ(a.disparity, b.disparity);
    EXPECT_NEAR(b.disparity, 14.4, 0.05);
  }
}

// On a slanted surface a fixed window has no exact match: the fits of three integer costs give a
// texture-weighted average of the window's disparities, the plane refinement the centre's.
TEST(StereoMatcher, PlaneRefinementFollowsASlantedSurface) {
  const Texture tex(test::seed() + 7);
  const double centre = kWindow.x + 0.5 * (kWindow.width - 1);
  const cv::Mat flat = render(tex, kSize, 0);
  StereoMatcher plane(config(Subpixel::Plane)), equi(config(Subpixel::Equiangular));
  double worst_plane = 0, worst_equi = 0;
  for (Side side : {Side::kLeft, Side::kRight}) {
    for (int k = 0; k <= 8; ++k) {
      const double d = 15 + k / 8.0, slope = 0.05;
      // Tracking the right image: right(x) = T(x + d(x)). The left: left(x) = T(x - d(x)).
      const cv::Mat slanted = render_slanted(tex, kSize, side == Side::kRight ? d : -d,
                                             side == Side::kRight ? slope : -slope, centre);
      const cv::Mat& left = side == Side::kLeft ? slanted : flat;
      const cv::Mat& right = side == Side::kLeft ? flat : slanted;
      const Match p = plane.match(left, right, side, kWindow);
      const Match e = equi.match(left, right, side, kWindow);
      ASSERT_TRUE(p.ok() && e.ok()) << to_string(p.reject) << ", " << to_string(e.reject);
      EXPECT_TRUE(p.plane_fit);
      EXPECT_FALSE(e.plane_fit);
      worst_plane = std::max(worst_plane, std::abs(p.disparity - d));
      worst_equi = std::max(worst_equi, std::abs(e.disparity - d));
    }
  }
  std::printf(
      "[stereo] slanted surface (0.05 px/px), worst |err| at the centre: plane %.4f, equiangular %.4f px\n",
      worst_plane, worst_equi);
  // Over 251 seeds (random textures) the plane's worst error was 0.006-0.064 px (median 0.013; 8 of the
  // first 60 seeds over the 0.03 this test asked before, e.g. 0.0319 with seed 1574332369) and at most
  // 0.66 of the equiangular fit's (median 0.12).
  EXPECT_LT(worst_plane, 0.1) << "seed " << test::seed();
  EXPECT_LT(worst_plane, worst_equi) << "seed " << test::seed();
}

// Where the refinement would sample outside the image the equiangular estimate stands.
TEST(StereoMatcher, PlaneRefinementFallsBackAtTheImageBorder) {
  const Texture tex(test::seed() + 8);
  const cv::Mat left = render(tex, kSize, 0);
  const cv::Mat right = render(tex, kSize, 5.3);
  StereoMatcher plane(config(Subpixel::Plane)), equi(config(Subpixel::Equiangular));
  // Left tracking at x = 6: the match starts at x - 5.3 = 0.7, too near the edge to interpolate.
  const cv::Rect border(6, 50, 48, 80);
  const Match p = plane.match(left, right, Side::kLeft, border);
  const Match e = equi.match(left, right, Side::kLeft, border);
  ASSERT_TRUE(p.ok()) << to_string(p.reject);
  EXPECT_FALSE(p.plane_fit);
  EXPECT_EQ(p.disparity, e.disparity);
  // Inside, on a fronto-parallel surface, it is as exact as the equiangular fit. (Not a fixed bound:
  // the equiangular error on a random texture at d = 5.3 reaches 0.035 px for 2 % of the seeds.)
  const Match inside = plane.match(left, right, Side::kLeft, kWindow);
  const Match inside_equi = equi.match(left, right, Side::kLeft, kWindow);
  ASSERT_TRUE(inside.ok() && inside_equi.ok());
  EXPECT_TRUE(inside.plane_fit);
  // Within 0.005 px of it: 1e-3 failed 1 of 41 seeds (24297128: 0.0271 against 0.0259 px).
  EXPECT_LE(std::abs(inside.disparity - 5.3), std::abs(inside_equi.disparity - 5.3) + 5e-3)
      << "seed " << test::seed();
  EXPECT_NEAR(inside.disparity, 5.3, 0.05);
}

TEST(StereoMatcher, RejectsBadArguments) {
  MatcherConfig bad = config();
  bad.max_disparity = -1;
  EXPECT_THROW(StereoMatcher{bad}, std::invalid_argument);
  MatcherConfig no_signal = config(Subpixel::Plane);
  no_signal.plane.intensity_weight = 0;
  no_signal.plane.gradient_weight = 0;
  EXPECT_THROW(StereoMatcher{no_signal}, std::invalid_argument);
  StereoMatcher matcher(config());
  const cv::Mat a(kSize, CV_8UC1, cv::Scalar(0)), b(cv::Size(100, 100), CV_8UC1, cv::Scalar(0));
  const cv::Mat c(kSize, CV_8UC3, cv::Scalar(0));
  EXPECT_THROW(matcher.match(a, b, Side::kLeft, cv::Rect(0, 0, 10, 10)), std::invalid_argument);
  EXPECT_THROW(matcher.match(a, c, Side::kLeft, cv::Rect(0, 0, 10, 10)), std::invalid_argument);
  EXPECT_THROW(matcher.match(a, a, Side::kLeft, cv::Rect(0, 0, 49, 10)), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::stereo
