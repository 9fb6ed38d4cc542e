// `headtrack eval` end to end on small files: the table, --json, and errors naming file and line.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <fstream>

#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

void write_files(const fs::path& dir, int truth_frames, const std::vector<int64_t>& pose_frames) {
  std::ofstream t(dir / "truth.csv");
  t << "# rig: 320x240, f = 500.000000 px, principal point (159.5, 119.5), baseline 300 mm, rectified\n"
       "frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y,face_w,face_h,"
       "disparity,"
       "visible_left,visible_right,fraction_left,fraction_right\n";
  for (int f = 0; f < truth_frames; ++f) {
    t << fmt::format("{},{:.6f},1,target,1,150,0,1000,100,100,80,100,40,40,150,1,1,1,1\n", f, f / 30.0);
  }
  std::ofstream p(dir / "poses.csv");
  p << track::pose_csv_header() << "\n";
  for (int64_t id : pose_frames) {
    track::Pose pose;
    pose.frame_id = id;
    pose.located = pose.valid = true;
    pose.side = track::Side::kLeft;
    pose.centre = {101, 99};
    pose.window = {40, 40};
    pose.smoothed_mm = pose.raw_mm = {151, 0, 1002};
    p << track::pose_csv_row(pose) << "\n";
  }
}

std::string eval_cmd(const fs::path& dir, const std::string& extra = "") {
  return fmt::format("{} eval --truth {} --poses {} {} 2>&1", test::headtrack_binary().string(),
                     (dir / "truth.csv").string(), (dir / "poses.csv").string(), extra);
}

TEST(EvalCli, TableAndJsonWithTheFaceBoxFallback) {
  test::TempDir dir;
  write_files(dir.path(), 12, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
  const auto table = test::run_command(eval_cmd(dir.path()));
  ASSERT_EQ(table.status, 0) << table.output;
  EXPECT_NE(table.output.find("FALLBACK"), std::string::npos) << table.output;
  EXPECT_NE(table.output.find("100.00 %  (12 correct of 12 target-visible frames)"), std::string::npos)
      << table.output;
  const auto json = test::run_command(eval_cmd(dir.path(), "--json --settle 2"));
  ASSERT_EQ(json.status, 0) << json.output;
  EXPECT_NE(json.output.find("\"schema\": \"headtrack-eval/1\""), std::string::npos) << json.output;
  EXPECT_NE(json.output.find("\"tracker_performance\": 1,"), std::string::npos) << json.output;
  // One static mark over frames 0..11, 10 frames after settling, error (1, 0, 2), no jitter; one mark
  // is no ruler: no static precision (5.3.9).
  EXPECT_NE(json.output.find("\"n\": 10, \"mean_error_mm\": [1, 0, 2], \"ruler_error_mm\": null, "
                             "\"jitter_mm\": [0, 0, 0]"),
            std::string::npos)
      << json.output;
  EXPECT_NE(json.output.find("\"precision_mm\": null"), std::string::npos) << json.output;
  EXPECT_NE(json.output.find("\"median_mm\": 2,"), std::string::npos) << json.output;
}

TEST(EvalCli, LabelsBesideTruthAreUsed) {
  test::TempDir dir;
  write_files(dir.path(), 2, {0, 1});
  fs::create_directories(dir.path() / "labels" / "left");
  fs::create_directories(dir.path() / "labels" / "right");
  // No map files: the labels folder is used, and the missing map is named.
  const auto r = test::run_command(eval_cmd(dir.path()));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("000000.png' is missing"), std::string::npos) << r.output;
}

TEST(EvalCli, ErrorsNameTheFileAndLine) {
  test::TempDir dir;
  write_files(dir.path(), 3, {0, 1, 5});
  auto r = test::run_command(eval_cmd(dir.path()));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("headtrack: error: '" + (dir.path() / "poses.csv").string() + "' line 4: frame 5"),
            std::string::npos)
      << r.output;
  r = test::run_command(fmt::format("{} eval --truth {} --poses {} 2>&1", test::headtrack_binary().string(),
                                    (dir.path() / "nope.csv").string(), (dir.path() / "poses.csv").string()));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nope.csv"), std::string::npos) << r.output;
  write_files(dir.path(), 3, {0, 1});
  r = test::run_command(eval_cmd(dir.path(), "--median-window 4"));
  EXPECT_EQ(r.status, 2);  // a usage error
  EXPECT_NE(r.output.find("--median-window"), std::string::npos) << r.output;
  r = test::run_command(eval_cmd(dir.path(), "--labels " + (dir.path() / "nolabels").string()));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--labels"), std::string::npos) << r.output;
  { std::ofstream(dir.path() / "poses.csv") << "garbage\n"; }
  r = test::run_command(eval_cmd(dir.path()));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("line 1"), std::string::npos) << r.output;
}

TEST(EvalCli, HelpDefinesTheMeasures) {
  const auto r = test::run_command(test::headtrack_binary().string() + " eval --help 2>&1");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("tracker performance rate (5.3.4)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("headtrack-eval/1"), std::string::npos);
}

}  // namespace
}  // namespace headtrack
