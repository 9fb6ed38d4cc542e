// The whole path, simulate -> train -> background -> track -> eval, on recordings that differ from the
// ones the defaults were tuned on (the teddy background instead of cones, other seeds, a sweep with
// three other people, a ruler and a static sequence), with assertions on the thesis's measures.
//
// The goals are printed beside each measure ("GOAL ... MET" or "GOAL ... MISSED by ...");
// the assertions are on what this build measures, at about 1.5-2x the measured error (or the missed
// frames), so a regression fails and an improvement shows in the output. Every measure asserted is
// asserted to exist (a depth error over n > 0 frames, jitter over measured frames): a run that
// locks nothing cannot pass. The recordings, the training and the tracker are deterministic (fixed
// seeds, the graph gives the serial runner's poses bit for bit), so the measures repeat exactly;
// where one of them changes, the comment's figures are to be measured again.
// Sizes: training needs its 512 frames (two users side by side in one profiles folder: the video
// person "u" and the dummy head "d"); the test recordings are short (150, 230, 60 frames) to keep the
// whole test near a minute. The video person is also measured standing still (ruler, static).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "support/test_support.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

std::string H() {
  return test::headtrack_binary().string();
}

void run(const std::string& cmd) {
  const auto r = test::run_command(cmd + " 2>&1");
  ASSERT_EQ(r.status, 0) << cmd << "\n" << r.output;
}

// Prints the goal and whether it is met; returns the measured value for the assertion.
void goal(const std::string& what, double measured, double goal_value, bool at_least, const char* unit) {
  const bool met = at_least ? measured >= goal_value : measured <= goal_value;
  fmt::print("GOAL {}: {} {:.3f} {}, measured {:.3f} {}: {}\n", what, at_least ? ">=" : "<=", goal_value,
             unit, measured, unit,
             met ? "MET" : fmt::format("MISSED by {:.3f} {}", std::abs(measured - goal_value), unit));
}

// The thesis's static precision (5.3.9: each ruler mark's displacement from the centre mark against the
// ruler's), over the marks with the whole face in view, and the absolute error beside it.
void print_static_precision(const eval::Evaluation& e) {
  if (e.worst_precision_mm) {
    for (int a = 0; a < 3; ++a) {
      goal(fmt::format("static precision (5.3.9, vs the ruler) axis {}", "xyz"[a]),
           (*e.worst_precision_mm)[a], 5, false, "mm");
    }
    fmt::print(
        "static precision over every mark, faces cut by the image border too: {:.2f} {:.2f} {:.2f} mm\n",
        (*e.worst_precision_any_mm)[0], (*e.worst_precision_any_mm)[1], (*e.worst_precision_any_mm)[2]);
  } else {
    fmt::print("GOAL static precision (5.3.9): NOT MEASURED (no measured mark away from the centre)\n");
  }
  if (e.worst_static_error_mm) {
    fmt::print("absolute error (mean smoothed - truth), worst mark: {:.2f} {:.2f} {:.2f} mm over {} marks\n",
               (*e.worst_static_error_mm)[0], (*e.worst_static_error_mm)[1], (*e.worst_static_error_mm)[2],
               e.marks.size());
  }
}

class E2eTracking : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto data = test::data_dir();
    if (!data) return;
    dir_ = new test::TempDir();
    const fs::path d = dir_->path();
    data_ = " --data " + data->string();
    const std::string bg = " --background middlebury:teddy";
    train_user("train", "u", "--target video --trajectory training --seed 11" + bg);
    train_user("dtrain", "d", "--target dummy --trajectory training --seed 12" + bg);
    run(H() + " simulate --out " + (d / "empty").string() + " --target none --frames 24 --seed 11" + bg +
        data_);
    run(H() + " background --input " + (d / "empty").string() + " --profiles " + (d / "prof").string());
    ready_ = !::testing::Test::HasFailure();
  }
  // Simulates a 512-frame training recording and trains `user` from it, the first ellipse being the
  // target's face box in the first frame of its truth.
  static void train_user(const std::string& rec, const std::string& user, const std::string& sim) {
    const fs::path d = dir_->path();
    run(H() + " simulate --out " + (d / rec).string() + " " + sim + data_);
    if (::testing::Test::HasFatalFailure()) return;
    const eval::Truth t = eval::read_truth_csv(d / rec / "truth.csv");
    const eval::TruthRow* r = t.target(0);
    const std::string ellipse = fmt::format("{},{},{},{}", std::lround(r->left.x), std::lround(r->left.y),
                                            std::lround(r->face_w), std::lround(r->face_h));
    run(H() + " train --input " + (d / rec).string() + " --user " + user + " --profiles " +
        (d / "prof").string() + " --ellipse-left " + ellipse);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!test::data_dir()) HEADTRACK_MISSING() << test::data_dir_hint();
    ASSERT_TRUE(ready_) << "training or background failed (see above)";
  }

  // Simulates `name` with `sim`, tracks it, evaluates it (in-process, and once through the CLI).
  static eval::Evaluation track_and_eval(const std::string& name, const std::string& sim,
                                         const std::string& user = "u") {
    const fs::path d = dir_->path();
    run(H() + " simulate --out " + (d / name).string() + " " + sim + data_);
    run(H() + " track --input " + (d / name).string() + " --user " + user + " --profiles " +
        (d / "prof").string() + " --poses " + (d / (name + ".csv")).string() + " --no-udp");
    const auto cli = test::run_command(H() + " eval --truth " + (d / name / "truth.csv").string() +
                                       " --poses " + (d / (name + ".csv")).string() + " 2>&1");
    EXPECT_EQ(cli.status, 0) << cli.output;
    fmt::print("--- {} ({})\n{}", name, sim, cli.output);
    const eval::Truth truth = eval::read_truth_csv(d / name / "truth.csv");
    const eval::PoseFile poses = eval::read_poses_for(d / (name + ".csv"), truth);
    eval::LabelMaps labels(d / name / "labels", {truth.rig.width, truth.rig.height});
    return eval::evaluate(truth, poses.poses, &labels);
  }

  static test::TempDir* dir_;
  static std::string data_;
  static bool ready_;
};
test::TempDir* E2eTracking::dir_ = nullptr;
std::string E2eTracking::data_;
bool E2eTracking::ready_ = false;

TEST_F(E2eTracking, SweepWithThreeOtherPeople) {
  const eval::Evaluation e = track_and_eval("sweep",
                                            "--target video:600 --trajectory sweep-x --others 3 --background "
                                            "middlebury:teddy --frames 150 --seed 7");
  ASSERT_EQ(e.frames, 150);
  ASSERT_TRUE(e.tracker_performance);
  goal("correct lock where the target is visible", 100 * *e.tracker_performance, 97, true, "%");
  goal("wrong-face lock", 100 * *e.wrong_face_rate, 1, false, "%");
  if (e.dynamic_max_mm) {
    goal("dynamic jitter x (max)", (*e.dynamic_max_mm)[0], 8, false, "mm");
    goal("dynamic jitter y (max)", (*e.dynamic_max_mm)[1], 8, false, "mm");
    goal("dynamic jitter z (max)", (*e.dynamic_max_mm)[2], 8, false, "mm");
  }
  // Measured 2026-12-17 (main 2fb68b7 + issue 14): 98.0 % correct of 150 visible frames (147, none
  // wrong), first lock at frame 0, dynamic jitter max x 6.65, y 2.94, z 2.17 mm, depth error median
  // 1.20 mm over 85 frames. Asserted at about 2x the 3 frames missed and 1.5-2x the errors.
  EXPECT_GE(*e.tracker_performance, 0.96);
  EXPECT_LE(e.wrong_face, 1);
  ASSERT_TRUE(e.time_to_lock_frames) << "the target was never locked";
  EXPECT_LE(*e.time_to_lock_frames, 2);
  ASSERT_GT(e.depth.n, 60) << "depth measured in too few frames";
  EXPECT_LE(e.depth.median_mm, 2.4);
  ASSERT_TRUE(e.dynamic_max_mm) << "no moving frame measured";
  EXPECT_LE((*e.dynamic_max_mm)[0], 10);
  EXPECT_LE((*e.dynamic_max_mm)[1], 5);
  EXPECT_LE((*e.dynamic_max_mm)[2], 4);
}

TEST_F(E2eTracking, RulerXyz) {
  const eval::Evaluation e = track_and_eval(
      "ruler",
      "--target video:300 --trajectory ruler-xyz --background middlebury:teddy --frames 230 --seed 9");
  ASSERT_EQ(e.frames, 230);
  goal("correct lock where the target is visible", 100 * *e.tracker_performance, 97, true, "%");
  print_static_precision(e);
  // The video person is not still at a mark (the video plays on), and its truth is a silhouette
  // estimate. Measured 2026-12-17: 89.5 % correct of 190 visible frames (170; 20 missed), no wrong
  // face, 8 marks, static precision x 5.67, y 2.55, z 5.37 mm, depth error median 1.13 mm over 150
  // frames. Asserted at about 1.5x.
  EXPECT_GE(*e.tracker_performance, 0.84);
  EXPECT_EQ(e.wrong_face, 0);  // nobody else in view
  EXPECT_GE(e.marks.size(), 6u) << "ruler marks measured";
  ASSERT_TRUE(e.worst_precision_mm) << "no static precision measured";
  EXPECT_LE((*e.worst_precision_mm)[0], 8.5);
  EXPECT_LE((*e.worst_precision_mm)[1], 4);
  EXPECT_LE((*e.worst_precision_mm)[2], 8);
  ASSERT_GT(e.depth.n, 100) << "depth measured in too few frames";
  EXPECT_LE(e.depth.median_mm, 2);
}

TEST_F(E2eTracking, Static) {
  const eval::Evaluation e = track_and_eval(
      "static", "--target video:900 --trajectory static --background middlebury:teddy --frames 60 --seed 13");
  ASSERT_EQ(e.frames, 60);
  if (e.worst_static_jitter_mm) {
    goal("static jitter x", (*e.worst_static_jitter_mm)[0], 1, false, "mm");
    goal("static jitter y", (*e.worst_static_jitter_mm)[1], 1, false, "mm");
    goal("static jitter z", (*e.worst_static_jitter_mm)[2], 1.5, false, "mm");
  }
  // Measured 2026-12-17: 100 % correct of the 60 frames, static jitter x 0.009, y 0.000, z 0.051 mm,
  // depth error median 1.93 mm over 60 frames. (Until 2026-12-13 it located no face here, and passed:
  // now a run without locks fails.)
  if (!e.worst_static_jitter_mm)
    fmt::print("GOAL static jitter: NOT MEASURED (no valid correct lock after settling)\n");
  EXPECT_EQ(e.wrong_face, 0);
  EXPECT_EQ(e.target_visible, 60);
  ASSERT_TRUE(e.tracker_performance);
  EXPECT_GE(*e.tracker_performance, 0.95);
  ASSERT_TRUE(e.worst_static_jitter_mm) << "no static jitter measured: the target was not tracked";
  EXPECT_LE((*e.worst_static_jitter_mm)[0], 0.02);
  EXPECT_LE((*e.worst_static_jitter_mm)[1], 0.01);
  EXPECT_LE((*e.worst_static_jitter_mm)[2], 0.1);
  ASSERT_GT(e.depth.n, 50) << "depth measured in too few frames";
  EXPECT_LE(e.depth.median_mm, 3);
}

// The thesis's dummy head (a still face, its own profile "d"), with the sensor's temporal noise.
TEST_F(E2eTracking, DummyRulerXyz) {
  const eval::Evaluation e = track_and_eval(
      "druler",
      "--target dummy --trajectory ruler-xyz --background middlebury:teddy --frames 230 --seed 9 --noise 1.5",
      "d");
  ASSERT_EQ(e.frames, 230);
  goal("correct lock where the target is visible", 100 * *e.tracker_performance, 97, true, "%");
  goal("correct-lock rate (of located visible frames)", 100 * *e.correct_lock_rate, 97, true, "%");
  print_static_precision(e);
  // Measured 2026-12-17: 94.7 % of the 190 visible frames correct (10 missed), 100 % of the located
  // ones; the 10 frames missed are the y = -300 mm mark, where the face is cut by the top of the image
  // (truth counts the target visible while its centre is in view). Static precision over the marks
  // with the whole face in view: x 1.84, y 4.17, z 4.65 mm; depth error median 0.36 mm over 158
  // frames. Asserted at about 1.5-2x.
  EXPECT_GE(*e.tracker_performance, 0.89);
  EXPECT_GE(*e.correct_lock_rate, 0.99);
  EXPECT_EQ(e.wrong_face, 0);
  EXPECT_GE(e.marks.size(), 14u) << "ruler marks measured";
  ASSERT_TRUE(e.worst_precision_mm) << "no static precision measured";
  EXPECT_LE((*e.worst_precision_mm)[0], 3);
  EXPECT_LE((*e.worst_precision_mm)[1], 6.5);
  EXPECT_LE((*e.worst_precision_mm)[2], 7);
  ASSERT_GT(e.depth.n, 100) << "depth measured in too few frames";
  EXPECT_LE(e.depth.median_mm, 0.7);
}

TEST_F(E2eTracking, DummyStaticOffCentre) {
  const eval::Evaluation e = track_and_eval("dstatic",
                                            "--target dummy --trajectory static --at 100,-50,1300 "
                                            "--background middlebury:teddy --frames 60 --seed 13 --noise 1.5",
                                            "d");
  ASSERT_EQ(e.frames, 60);
  ASSERT_EQ(e.marks.size(), 1u) << "the static segment was not measured";
  for (int a = 0; a < 3; ++a) {
    goal(fmt::format("absolute error (one position) axis {}", "xyz"[a]),
         std::abs(e.marks[0].mean_error_mm[a]), 5, false, "mm");
    goal(fmt::format("static jitter axis {}", "xyz"[a]), e.marks[0].jitter_mm[a], a == 2 ? 1.5 : 1, false,
         "mm");
  }
  goal("correct lock where the target is visible", 100 * *e.tracker_performance, 97, true, "%");
  // One position, so no ruler displacement (5.3.9): the absolute error is the figure here. Measured
  // 2026-12-17: 100 % correct locks, |error| x 2.54, y 0.79, z 0.62 mm, jitter 0.023 / 0.010 /
  // 0.123 mm, depth error median 0.61 mm over 60 frames. Asserted at about 1.5-2x.
  EXPECT_GE(*e.tracker_performance, 0.97);
  EXPECT_LE(std::abs(e.marks[0].mean_error_mm[0]), 4);
  EXPECT_LE(std::abs(e.marks[0].mean_error_mm[1]), 1.5);
  EXPECT_LE(std::abs(e.marks[0].mean_error_mm[2]), 1.2);
  EXPECT_LE(e.marks[0].jitter_mm[0], 0.05);
  EXPECT_LE(e.marks[0].jitter_mm[1], 0.02);
  EXPECT_LE(e.marks[0].jitter_mm[2], 0.25);
  ASSERT_GT(e.depth.n, 50) << "depth measured in too few frames";
  EXPECT_LE(e.depth.median_mm, 1.2);
}

}  // namespace
}  // namespace headtrack
