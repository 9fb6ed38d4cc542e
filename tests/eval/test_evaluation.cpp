// Every measure of stages/eval on synthetic truth and poses with exact expected numbers.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/evaluation.hpp"
#include "eval_test_util.hpp"

namespace headtrack::eval {
namespace {

using testing::FrameLabels;
using testing::pose;
using testing::target_row;
using testing::test_rig;

TEST(EvalStats, MedianAndNearestRankP95) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2);
  EXPECT_DOUBLE_EQ(median({4, 1, 3, 2}), 2.5);
  std::vector<double> v20, v100;
  for (int i = 1; i <= 20; ++i) v20.push_back(21 - i);
  for (int i = 1; i <= 100; ++i) v100.push_back(i);
  EXPECT_DOUBLE_EQ(p95(v20), 19);
  EXPECT_DOUBLE_EQ(p95(v100), 95);
  EXPECT_DOUBLE_EQ(p95({7}), 7);
}

// Frames 0..9, the target visible in 2..9 (it moves every frame: no static segment).
Truth moving_truth(int frames, int first_visible) {
  Truth t;
  t.file = "truth.csv";
  t.rig = test_rig();
  for (int f = 0; f < frames; ++f)
    t.frames[f].push_back(target_row(f, {10.0 * f, 0, 1000}, f >= first_visible));
  return t;
}

TEST(Eval, RatesAndTimeToFirstLockByLabels) {
  const Truth t = moving_truth(10, 2);
  // 0 not located, 1 non-face, 2 not located, 3 correct, 4 wrong, 5 6 correct, 7 non-face, 8 9 correct.
  FrameLabels labels;
  std::vector<track::Pose> poses;
  const int label[10] = {0, 0, 0, 1, 3, 1, 1, 0, 1, 1};
  for (int f = 0; f < 10; ++f) {
    poses.push_back(pose(f, f != 0 && f != 2));
    labels.by_frame[f] = label[f];
  }
  const Evaluation e = evaluate(t, poses, &labels);
  EXPECT_TRUE(e.by_labels);
  EXPECT_EQ(e.frames, 10);
  EXPECT_EQ(e.target_visible, 8);
  EXPECT_EQ(e.correct, 5);
  EXPECT_EQ(e.wrong_face, 1);
  EXPECT_EQ(e.non_face, 2);
  EXPECT_EQ(e.not_located, 2);
  EXPECT_DOUBLE_EQ(*e.tracker_performance, 5.0 / 8);
  EXPECT_DOUBLE_EQ(*e.correct_lock_rate, 5.0 / 7);
  EXPECT_DOUBLE_EQ(*e.wrong_face_rate, 0.1);
  EXPECT_DOUBLE_EQ(*e.non_face_rate, 0.2);
  EXPECT_EQ(*e.first_visible_frame, 2);
  EXPECT_EQ(*e.first_lock_frame, 3);
  EXPECT_EQ(*e.time_to_lock_frames, 1);
  EXPECT_NEAR(*e.time_to_lock_s, 1.0 / 30, 1e-12);
  EXPECT_EQ(e.per_frame[4], Lock::kWrongFace);
}

TEST(Eval, MissingPosesCountAsNotLocatedAndNoLockIsNever) {
  const Truth t = moving_truth(4, 0);
  const std::vector<track::Pose> poses{pose(1, false)};
  const Evaluation e = evaluate(t, poses, nullptr);
  EXPECT_EQ(e.frames_without_pose, 3);
  EXPECT_EQ(e.not_located, 4);
  EXPECT_DOUBLE_EQ(*e.tracker_performance, 0);
  EXPECT_FALSE(e.correct_lock_rate);  // nothing located: no denominator
  EXPECT_FALSE(e.time_to_lock_frames);
  EXPECT_FALSE(e.dynamic_max_mm);
  EXPECT_TRUE(e.resolution.empty());
}

TEST(Eval, FaceBoxFallbackClassifiesBySide) {
  Truth t;
  t.rig = test_rig();
  for (int f = 0; f < 4; ++f) {
    TruthRow a = target_row(f, {0, 0, 1000});
    TruthRow b = target_row(f, {0, 0, 1000});
    b.person = 2;
    b.left = {200, 100};
    b.right = {180, 100};
    t.frames[f] = {a, b};
  }
  std::vector<track::Pose> poses;
  for (int f = 0; f < 4; ++f) poses.push_back(pose(f, true));
  poses[0].centre = {120, 80};   // on the box edge: correct
  poses[1].centre = {121, 100};  // just outside the target's box: non-face
  poses[2].centre = {200, 110};  // the other person's box: wrong face
  poses[3].side = track::Side::kRight;
  poses[3].centre = {80, 100};  // the target's right box
  const Evaluation e = evaluate(t, poses, nullptr);
  EXPECT_FALSE(e.by_labels);
  ASSERT_EQ(e.per_frame.size(), 4u);
  EXPECT_EQ(e.per_frame[0], Lock::kCorrect);
  EXPECT_EQ(e.per_frame[1], Lock::kNonFace);
  EXPECT_EQ(e.per_frame[2], Lock::kWrongFace);
  EXPECT_EQ(e.per_frame[3], Lock::kCorrect);
  EXPECT_NE(format_table(e).find("FALLBACK"), std::string::npos);
}

TEST(Eval, StaticPrecisionAndJitterPerMark) {
  Truth t;
  t.rig = test_rig();
  std::vector<track::Pose> poses;
  for (int f = 0; f < 20; ++f) {
    const cv::Point3d truth = f < 10 ? cv::Point3d(0, 0, 1000) : cv::Point3d(100, 0, 1000);
    t.frames[f].push_back(target_row(f, truth));
    cv::Point3d s;
    if (f < 10) {
      s = {f % 2 == 0 ? 2.0 : 4.0, 0, 1000.5};  // mean error x 3, z 0.5; jitter x 1
    } else {
      s = {f < 12 ? 50.0 : 99.0, 0, 1000.5};  // frames 10, 11 settle; error x -1
    }
    poses.push_back(pose(f, true, s, true));
  }
  EvalConfig c;
  c.settle_frames = 2;
  const Evaluation e = evaluate(t, poses, nullptr, c);
  ASSERT_EQ(e.marks.size(), 2u);
  EXPECT_EQ(e.marks[0].first_frame, 0);
  EXPECT_EQ(e.marks[0].last_frame, 9);
  EXPECT_EQ(e.marks[0].n, 8);
  EXPECT_NEAR(e.marks[0].mean_error_mm[0], 3, 1e-9);
  EXPECT_NEAR(e.marks[0].mean_error_mm[1], 0, 1e-9);
  EXPECT_NEAR(e.marks[0].mean_error_mm[2], 0.5, 1e-9);
  EXPECT_NEAR(e.marks[0].jitter_mm[0], 1, 1e-9);
  EXPECT_NEAR(e.marks[0].jitter_mm[2], 0, 1e-9);
  EXPECT_DOUBLE_EQ(e.marks[1].truth_mm[0], 100);
  EXPECT_EQ(e.marks[1].n, 8);
  EXPECT_NEAR(e.marks[1].mean_error_mm[0], -1, 1e-9);
  EXPECT_NEAR(e.marks[1].jitter_mm[0], 0, 1e-9);
  EXPECT_NEAR((*e.worst_static_error_mm)[0], 3, 1e-9);
  EXPECT_NEAR((*e.worst_static_error_mm)[2], 0.5, 1e-9);
  EXPECT_NEAR(*e.worst_static_error_norm_mm, std::sqrt(9.25), 1e-9);
  EXPECT_NEAR((*e.worst_static_jitter_mm)[0], 1, 1e-9);
  EXPECT_FALSE(e.dynamic_max_mm);  // every frame is in a static segment
  // Two positions: the median position's nearest mark is the first (ties: the earliest), the origin.
  ASSERT_TRUE(e.reference_mark);
  EXPECT_EQ(*e.reference_mark, 0u);
  ASSERT_TRUE(e.worst_precision_mm);
  EXPECT_NEAR((*e.worst_precision_mm)[0], 4, 1e-9);  // the tracker moved 96 mm for the ruler's 100
  EXPECT_NEAR((*e.worst_precision_mm)[2], 0, 1e-9);  // the constant z offset cancels
  EXPECT_NEAR((*e.marks[1].ruler_error_mm)[0], -4, 1e-9);
  // Too few frames after settling: not reported.
  c.min_static_frames = 9;
  EXPECT_TRUE(evaluate(t, poses, nullptr, c).marks.empty());
}

// The thesis's static precision (5.3.9): displacements from the origin mark against the ruler's. A ruler
// that comes back to its centre gives several origin marks; the median of their errors is the origin,
// so one glitch at the centre does not move the other marks' figures.
TEST(Eval, StaticPrecisionIsTheRulerDisplacementFromTheCentre) {
  Truth t;
  t.rig = test_rig();
  std::vector<track::Pose> poses;
  // Marks of 5 frames: x = 0, -100, 0, +100, 0, +200; the tracker reads 5 mm too far right everywhere,
  // except at +100 (+3 mm: a 2 mm scale error), at the second centre mark (a 20 mm glitch) and at +200,
  // where the face is cut by the image border (35 mm).
  const double truth_x[] = {0, -100, 0, 100, 0, 200};
  const double error_x[] = {5, 5, 25, 3, 5, 35};
  for (int f = 0; f < 30; ++f) {
    const int k = f / 5;
    TruthRow row = target_row(f, {truth_x[k], 0, 1000});
    if (k == 5) row.left.x = 310;  // the 40 px face box reaches past x = 319.5
    t.frames[f].push_back(row);
    track::Pose p = pose(f, true, {truth_x[k] + error_x[k], 1, 1000}, true);
    p.centre = row.left;  // a correct lock by the face-box fallback
    poses.push_back(p);
  }
  EvalConfig c;
  c.settle_frames = 0;
  const Evaluation e = evaluate(t, poses, nullptr, c);
  ASSERT_EQ(e.marks.size(), 6u);
  ASSERT_TRUE(e.reference_mark);
  EXPECT_EQ(*e.reference_mark, 0u);  // the median x of the marks is 0
  EXPECT_EQ(e.reference_marks, 3);
  EXPECT_FALSE(e.marks[5].face_inside);
  ASSERT_TRUE(e.worst_precision_mm);
  EXPECT_NEAR((*e.worst_precision_mm)[0], 2, 1e-9);  // neither the centre glitch nor the cut face
  EXPECT_NEAR((*e.worst_precision_mm)[1], 0, 1e-9);  // the constant y offset cancels
  ASSERT_TRUE(e.worst_precision_any_mm);
  EXPECT_NEAR((*e.worst_precision_any_mm)[0], 30, 1e-9);  // every mark away from the centre
  EXPECT_NEAR((*e.marks[1].ruler_error_mm)[0], 0, 1e-9);
  EXPECT_NEAR((*e.marks[3].ruler_error_mm)[0], -2, 1e-9);
  EXPECT_NEAR((*e.marks[2].ruler_error_mm)[0], 20, 1e-9);
  EXPECT_NEAR((*e.worst_static_error_mm)[0], 35, 1e-9);  // the absolute error sees everything
  const std::string table = format_table(e);
  EXPECT_NE(table.find("static precision (5.3.9)"), std::string::npos) << table;
  EXPECT_NE(table.find("face cut by the image border"), std::string::npos) << table;
  EXPECT_NE(format_json(e).find("\"reference_marks\": 3"), std::string::npos);
}

TEST(Eval, DynamicJitterResolutionAndDepthError) {
  const Truth t = moving_truth(20, 0);
  std::vector<track::Pose> poses;
  for (int f = 0; f < 20; ++f) {
    // A constant lag of 5 mm in x, one 3 mm spike at frame 10; z off by 2 (raw by -1).
    track::Pose p = pose(f, true, {10.0 * f + 5 + (f == 10 ? 3 : 0), 0, 1002}, true);
    p.raw_mm.z = 999;
    poses.push_back(p);
  }
  EvalConfig c;
  c.median_window = 5;
  const Evaluation e = evaluate(t, poses, nullptr, c);
  EXPECT_TRUE(e.marks.empty());
  EXPECT_EQ(e.moving_segments, 1);
  EXPECT_EQ(e.dynamic_n, 20);
  EXPECT_NEAR((*e.dynamic_max_mm)[0], 3, 1e-9);  // the lag is not jitter, the spike is
  EXPECT_NEAR((*e.dynamic_p95_mm)[0], 0, 1e-9);  // 19 of 20 deviations are 0
  EXPECT_NEAR((*e.dynamic_max_mm)[2], 0, 1e-9);
  EXPECT_NEAR((*e.smallest_step_mm)[0], 7, 1e-9);  // 10 everywhere, 13 and 7 around the spike
  EXPECT_DOUBLE_EQ((*e.smallest_step_mm)[1], 0);
  EXPECT_EQ(e.depth.n, 20);
  EXPECT_NEAR(e.depth.median_mm, 2, 1e-9);
  EXPECT_NEAR(e.depth.p95_mm, 2, 1e-9);
  EXPECT_NEAR(e.depth.raw_median_mm, 1, 1e-9);
  ASSERT_EQ(e.resolution.size(), 3u);
  EXPECT_DOUBLE_EQ(e.resolution[1].z_mm, 1000);
  EXPECT_DOUBLE_EQ(e.resolution[1].xy_mm_per_px, 2);                             // z / f
  EXPECT_NEAR(e.resolution[1].z_mm_per_px, 1000.0 * 1000 / (300 * 500), 1e-12);  // z^2 / (b f)
}

TEST(Eval, WrongLocksAreNotMeasured) {
  const Truth t = moving_truth(6, 0);
  FrameLabels labels;
  std::vector<track::Pose> poses;
  for (int f = 0; f < 6; ++f) {
    poses.push_back(pose(f, true, {10.0 * f, 0, f < 3 ? 1000.0 : 5000.0}, true));
    labels.by_frame[f] = f < 3 ? 1 : 2;
  }
  const Evaluation e = evaluate(t, poses, &labels);
  EXPECT_EQ(e.depth.n, 3);
  EXPECT_DOUBLE_EQ(e.depth.p95_mm, 0);
}

TEST(Eval, JsonHasTheSchemaAndNulls) {
  const Truth t = moving_truth(3, 5);  // never visible
  const std::vector<track::Pose> poses{pose(0, false)};
  const std::string j = format_json(evaluate(t, poses, nullptr));
  EXPECT_NE(j.find("\"schema\": \"headtrack-eval/1\""), std::string::npos);
  EXPECT_NE(j.find("\"tracker_performance\": null"), std::string::npos);
  EXPECT_NE(j.find("\"wrong_face\": 0,"), std::string::npos);
  EXPECT_NE(j.find("\"classification\": \"face-boxes\""), std::string::npos);
}

TEST(Eval, BadConfigIsRejected) {
  const Truth t = moving_truth(3, 0);
  EvalConfig c;
  c.median_window = 4;
  EXPECT_THROW(evaluate(t, {}, nullptr, c), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::eval
