// Region-of-interest feedback without cameras: what the planner asks each camera to read for a face
// the tracker reports, when it keeps a region, when it goes back to the full frame, and the hand-over.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "capture/roi_planner.hpp"

namespace headtrack::capture {
namespace {

const cv::Size kFrame{320, 240};

RoiPlannerOptions options() {
  RoiPlannerOptions o;
  o.frame = kFrame;
  o.margin_px = 10;
  o.lead_frames = 0;
  o.min_disparity = 40;
  o.max_disparity = 120;
  o.disparity_margin = 16;
  return o;
}

FaceObservation face_at(double x, double y, double disparity = 0, bool left = true) {
  FaceObservation f;
  f.located = true;
  f.left_tracked = left;
  f.centre = {x, y};
  f.window = {40, 48};
  f.disparity = disparity;
  return f;
}

bool contains(const cv::Rect& outer, const cv::Rect& inner) {
  return (outer & inner) == inner;
}

TEST(RoiPlanner, ReadsTheSearchAreaAndItsStereoPartnerOnTheSameRows) {
  RoiPlanner p(options());
  const StereoRegions r = p.update(face_at(200, 120));
  // The tracked (left) image: the centre +- 1.5 window, plus the margin.
  EXPECT_TRUE(contains(r.left, cv::Rect(200 - 60, 120 - 72, 120, 144)));
  EXPECT_LE(r.left.width, 120 + 2 * 10 + 2);
  // The right image: the same area shifted left by every disparity of the range (40..120).
  EXPECT_TRUE(contains(r.right, cv::Rect(200 - 60 - 120, 120 - 72, 120 + 80, 144)));
  EXPECT_EQ(r.left.y, r.right.y);
  EXPECT_EQ(r.left.height, r.right.height);
  EXPECT_LT(r.left.area(), cv::Rect({0, 0}, kFrame).area());
}

TEST(RoiPlanner, AKnownDisparityNarrowsThePartnerWindow) {
  RoiPlanner p(options());
  const StereoRegions wide = p.update(face_at(200, 120));
  RoiPlanner q(options());
  const StereoRegions narrow = q.update(face_at(200, 120, 80));
  EXPECT_LT(narrow.right.width, wide.right.width);
  // 80 +- 16 px.
  EXPECT_TRUE(contains(narrow.right, cv::Rect(200 - 60 - 96, 120 - 72, 120 + 32, 144)));
}

TEST(RoiPlanner, ARightTrackedFaceShiftsTheLeftWindowTheOtherWay) {
  RoiPlanner p(options());
  const StereoRegions r = p.update(face_at(100, 120, 80, /*left=*/false));
  EXPECT_TRUE(contains(r.right, cv::Rect(100 - 60, 120 - 72, 120, 144)));
  EXPECT_TRUE(contains(r.left, cv::Rect(100 - 60 + 64, 120 - 72, 120 + 32, 144)));
  EXPECT_EQ(r.left.y, r.right.y);
}

TEST(RoiPlanner, KeepsTheRegionWhileTheFaceStaysInsideAndMovesItWhenItWouldNot) {
  RoiPlanner p(options());
  const StereoRegions first = p.update(face_at(200, 120, 80));
  EXPECT_EQ(p.update(face_at(203, 121, 80)), first) << "a small move inside the margin keeps the region";
  const StereoRegions moved = p.update(face_at(230, 121, 80));
  EXPECT_NE(moved, first);
  EXPECT_GT(moved.left.x, first.left.x);
}

// Once a region is held its size stays while the face fits in it: a change of place is a move (the
// cameras take it while streaming), the regions still hold what the next frames need, on the same rows.
TEST(RoiPlanner, MovesAHeldRegionWithoutChangingItsSize) {
  RoiPlannerOptions o = options();
  o.lead_frames = 3;  // the need's width follows the speed, which changes every frame
  RoiPlanner p(o);
  const StereoRegions first = p.update(face_at(170, 100, 80));
  StereoRegions last = first;
  int moves = 0;
  double x = 170;
  for (int k = 1; k <= 25; ++k) {  // 2 to 4 px a frame to the right, 1 px down, the disparity drifting
    x += 2 + k % 3;
    const double y = 100 + 1.0 * k, d = 80 + 0.2 * k;
    const StereoRegions r = p.update(face_at(x, y, d));
    EXPECT_EQ(r.left.size(), first.left.size()) << "frame " << k;
    EXPECT_EQ(r.right.size(), first.right.size()) << "frame " << k;
    EXPECT_EQ(r.left.y, r.right.y) << "frame " << k;
    EXPECT_TRUE(contains(cv::Rect({0, 0}, kFrame), r.left) && contains(cv::Rect({0, 0}, kFrame), r.right));
    // What the frame needs (lead_frames 0): the face +- 1.5 windows; the right image shifted by 80 +- 16
    // and the disparity's change.
    EXPECT_TRUE(contains(
        r.left, cv::Rect(cv::Point(static_cast<int>(x) - 60, static_cast<int>(y) - 72), cv::Size(120, 144))))
        << "frame " << k << ": " << r.left;
    EXPECT_TRUE(
        contains(r.right, cv::Rect(cv::Point(static_cast<int>(x - 60 - d - 16), static_cast<int>(y) - 72),
                                   cv::Size(120 + 32, 144))))
        << "frame " << k << ": " << r.right;
    moves += r != last;
    last = r;
  }
  EXPECT_GE(moves, 2) << "the face crossed " << 25 * 3 << " px";
  EXPECT_GT(last.left.x, first.left.x);
}

TEST(RoiPlanner, SetsANewSizeWhenTheFaceNoLongerFitsOrTheRegionIsFarTooLarge) {
  RoiPlanner p(options());
  const StereoRegions first = p.update(face_at(200, 120, 80));
  FaceObservation bigger = face_at(200, 120, 80);
  bigger.window = {64, 72};  // needs 192 x 216 in the left image: more than the held region
  const StereoRegions grown = p.update(bigger);
  EXPECT_GT(grown.left.width, first.left.width);
  EXPECT_GT(grown.left.height, first.left.height);
  EXPECT_TRUE(contains(grown.left, cv::Rect(200 - 96, 120 - 108, 192, 216)));
  EXPECT_EQ(grown.left.y, grown.right.y);
  EXPECT_EQ(grown.left.height, grown.right.height);
  // A slightly smaller face keeps the size.
  FaceObservation smaller = bigger;
  smaller.window = {58, 66};
  EXPECT_EQ(p.update(smaller), grown);
  // The first face again: the held region has more than twice the area a new one would, so it shrinks.
  ASSERT_GT(grown.left.area(), 2 * first.left.area());
  const StereoRegions shrunk = p.update(face_at(200, 120, 80));
  EXPECT_EQ(shrunk, first) << "the region a new face there gets";
}

TEST(RoiPlanner, AMoveToTheFrameEdgeKeepsTheSizeInsideTheFrame) {
  RoiPlanner p(options());
  const StereoRegions first = p.update(face_at(160, 120, 80));
  const StereoRegions r = p.update(face_at(250, 90, 80));  // the left window's need reaches x 310
  EXPECT_EQ(r.left.size(), first.left.size());
  EXPECT_LE(r.left.br().x, kFrame.width);
  EXPECT_TRUE(contains(r.left, cv::Rect(250 - 60, 90 - 72, 120, 144)));
  EXPECT_EQ(r.left.y, r.right.y);
}

TEST(RoiPlanner, LooksAheadAlongTheFacesMotion) {
  RoiPlannerOptions o = options();
  o.lead_frames = 5;
  RoiPlanner still(o), moving(o);
  still.update(face_at(150, 120, 80));
  const StereoRegions a = still.update(face_at(150, 120, 80));
  moving.update(face_at(146, 120, 80));
  const StereoRegions b = moving.update(face_at(150, 120, 80));  // 4 px a frame to the right
  EXPECT_GE(b.left.br().x, a.left.br().x + 5 * 4 - 1);
}

TEST(RoiPlanner, GoesBackToTheFullFrameWhenTheFaceIsLost) {
  RoiPlanner p(options());
  EXPECT_NE(p.update(face_at(200, 120, 80)), p.full_frame());
  FaceObservation lost;
  EXPECT_EQ(p.update(lost), p.full_frame());
}

TEST(RoiPlanner, ClipsToTheFrame) {
  RoiPlanner p(options());
  const StereoRegions r = p.update(face_at(10, 230, 80));
  const cv::Rect frame({0, 0}, kFrame);
  EXPECT_TRUE(contains(frame, r.left));
  EXPECT_TRUE(contains(frame, r.right));
  EXPECT_FALSE(r.left.empty());
}

TEST(RectifiedToRaw, MapsThroughTheRemapTables) {
  // A rectification that moves every pixel 5 right and 3 down in the raw image.
  cv::Mat mx(kFrame, CV_32FC1), my(kFrame, CV_32FC1);
  for (int v = 0; v < kFrame.height; ++v)
    for (int u = 0; u < kFrame.width; ++u) {
      mx.at<float>(v, u) = static_cast<float>(u + 5);
      my.at<float>(v, u) = static_cast<float>(v + 3);
    }
  const RectifiedToRaw m(mx, my);
  const cv::Rect raw = m.map(cv::Rect(100, 50, 40, 30), kFrame);
  EXPECT_TRUE(contains(raw, cv::Rect(105, 53, 40, 30)));
  EXPECT_LE(raw.width, 40 + 3);
  EXPECT_EQ(RectifiedToRaw().map(cv::Rect(100, 50, 40, 30), kFrame), cv::Rect(100, 50, 40, 30));
}

TEST(RegionRequests, SaysEachChangeOnceAndCountsIt) {
  RegionRequests req{RoiPlanner(options())};
  FaceObservation lost;
  EXPECT_FALSE(req.observe(lost)) << "the cameras start at the full frame: nothing to change";
  const auto r = req.observe(face_at(200, 120, 80));
  ASSERT_TRUE(r);
  EXPECT_NE(r->left, cv::Rect({0, 0}, kFrame));
  EXPECT_FALSE(req.observe(face_at(201, 120, 80))) << "the same region";
  const auto back = req.observe(lost);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->left, cv::Rect({0, 0}, kFrame));
  EXPECT_EQ(req.stats().changes, 2);
  EXPECT_EQ(req.stats().full_frame_returns, 1);
  EXPECT_EQ(req.stats().moves, 0);
  ASSERT_TRUE(req.observe(face_at(200, 120, 80)));
  const auto moved = req.observe(face_at(240, 120, 80));  // outside the region, fits its size: a move
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->left.size(), r->left.size());
  EXPECT_NE(moved->left.x, r->left.x);
  EXPECT_EQ(req.stats().changes, 4);
  EXPECT_EQ(req.stats().moves, 1);
}

}  // namespace
}  // namespace headtrack::capture
