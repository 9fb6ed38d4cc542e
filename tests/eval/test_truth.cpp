// Reading truth.csv, label maps and poses files back for the evaluation; errors name file and line.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "eval/truth.hpp"
#include "eval_test_util.hpp"
#include "io/frame_source.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::eval {
namespace {

const char* kHeader =
    "# headtrack simulate: ground truth\n"
    "# rig: 320x240, f = 523.341000 px, principal point (159.5, 119.5), baseline 300 mm, rectified "
    "(calib.yml)\n"
    "frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y,face_w,face_h,disparity,"
    "visible_left,visible_right,fraction_left,fraction_right\n";
const char* kRow0 =
    "0,0.000000,1,target,1,150.0000,16.1054,1676.7780,206.3163,124.5266,112.6837,124.5266,"
    "38.7014,48.3768,93.6325,1,1,0.9375,0.9274\n";
const char* kRow0b = "0,0.000000,2,other,0,1.0,2.0,3000.0,1,2,3,4,5,6,7,0,1,0.0,0.5\n";
const char* kRow1 =
    "1,0.033333,1,target,1,150.0000,16.1054,1676.7780,206.3163,124.5266,112.6837,124.5266,"
    "38.7014,48.3768,93.6325,1,1,0.9375,0.9274\n";

Truth parse(const std::string& s) {
  std::istringstream in(s);
  return parse_truth_csv(in, "t.csv");
}

std::string error_of(const std::string& s) {
  try {
    parse(s);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TruthCsv, ParsesRigAndRows) {
  const Truth t = parse(std::string(kHeader) + kRow0 + kRow0b + kRow1);
  EXPECT_EQ(t.rig.width, 320);
  EXPECT_EQ(t.rig.height, 240);
  EXPECT_DOUBLE_EQ(t.rig.focal_px, 523.341);
  EXPECT_DOUBLE_EQ(t.rig.baseline_mm, 300);
  ASSERT_EQ(t.frames.size(), 2u);
  ASSERT_EQ(t.frames.at(0).size(), 2u);
  const TruthRow* r = t.target(0);
  ASSERT_NE(r, nullptr);
  EXPECT_DOUBLE_EQ(r->position_mm.z, 1676.778);
  EXPECT_DOUBLE_EQ(r->left.x, 206.3163);
  EXPECT_DOUBLE_EQ(r->face_h, 48.3768);
  EXPECT_TRUE(r->visible);
  EXPECT_EQ(r->line, 4);
  const TruthRow& o = t.frames.at(0)[1];
  EXPECT_EQ(o.person, 2);
  EXPECT_FALSE(o.visible_left);
  EXPECT_TRUE(o.visible_right);
  EXPECT_DOUBLE_EQ(o.fraction_right, 0.5);
}

TEST(TruthCsv, ReadsWhatTheSimulatorWrites) {
  // The header of the simulator itself, so a change of its format shows here.
  sim::RigConfig rc;
  const sim::Rig rig(rc);
  const std::string h = sim::truth_csv_header(rig, {"target"}, {"note"});
  const Truth t = parse(h + kRow0);
  EXPECT_EQ(t.rig.width, rig.size().width);
  EXPECT_NEAR(t.rig.focal_px, rig.focal_px(), 1e-6);
  EXPECT_DOUBLE_EQ(t.rig.baseline_mm, rig.baseline_mm());
}

TEST(TruthCsv, ErrorsNameFileAndLine) {
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,1,target,1,abc,0,0,0,0,0,0,0,0,0,1,1,1,1\n")
                .find("'t.csv' line 4"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,1\n").find("line 4: expected 19 columns"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + kRow0 + kRow0).find("line 5: frame 0 person 1 appears twice"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,1,target,2,1,0,0,0,0,0,0,0,0,0,1,1,1,1\n").find("visible"),
            std::string::npos);
  EXPECT_NE(error_of("frame,x\n").find("column header"), std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader).substr(std::string(kHeader).find("frame,")) + kRow0).find("rig"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + kRow0b).find("person 1"), std::string::npos);
  EXPECT_NE(error_of("").find("no column header"), std::string::npos);
}

TEST(PoseFile, FramesNotInTruthNameTheLine) {
  test::TempDir dir;
  const Truth t = parse(std::string(kHeader) + kRow0 + kRow1);
  auto write = [&](const std::vector<int64_t>& ids) {
    std::ofstream out(dir.path() / "p.csv");
    out << track::pose_csv_header() << "\n";
    for (int64_t id : ids) {
      track::Pose p;
      p.frame_id = id;
      out << track::pose_csv_row(p) << "\n\n";  // empty lines between rows: still counted
    }
  };
  write({0, 1});
  const PoseFile ok = read_poses_for(dir.path() / "p.csv", t);
  ASSERT_EQ(ok.poses.size(), 2u);
  EXPECT_EQ(ok.lines[1], 4);
  write({0, 7});
  try {
    read_poses_for(dir.path() / "p.csv", t);
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("p.csv' line 4: frame 7 is not a frame of 't.csv'"),
              std::string::npos)
        << e.what();
  }
  write({1, 1});
  EXPECT_THROW(read_poses_for(dir.path() / "p.csv", t), io::InputError);
  EXPECT_THROW(read_poses_for(dir.path() / "missing.csv", t), io::InputError);
}

// Several users at once (track --max-users N): N consecutive rows a frame, each user named once a frame.
TEST(PoseFile, SeveralRowsAFrameAreTracks) {
  test::TempDir dir;
  const Truth t = parse(std::string(kHeader) + kRow0 + kRow1);
  // rows: (frame, user or -1 for a free track)
  auto write = [&](const std::vector<std::pair<int64_t, int>>& rows) {
    std::ofstream out(dir.path() / "p.csv");
    out << track::pose_csv_header() << "\n";
    for (const auto& [id, user] : rows) {
      track::Pose p;
      p.frame_id = id;
      p.located = user >= 0;
      p.side = user >= 0 ? Side::kLeft : Side::kNone;
      p.user = user;
      if (p.located) {
        p.centre = {100, 100};
        p.window = {40, 48};
        p.level = 0;
      }
      out << track::pose_csv_row(p, user == 0 ? "ann" : user == 1 ? "bob" : "") << "\n";
    }
  };
  write({{0, 0}, {0, 1}, {1, -1}, {1, 1}});
  const PoseFile ok = read_poses_for(dir.path() / "p.csv", t);
  EXPECT_EQ(ok.rows_per_frame, 2);
  EXPECT_EQ(ok.users, (std::vector<std::string>{"ann", "bob"}));
  const auto error = [&] {
    try {
      read_poses_for(dir.path() / "p.csv", t);
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  write({{0, 0}, {0, 1}, {1, 1}, {1, 1}});
  EXPECT_NE(error().find("line 5: frame 1 names user 'bob' twice"), std::string::npos) << error();
  write({{0, 0}, {0, 1}, {1, 1}});
  EXPECT_NE(error().find("fewer than 2 rows"), std::string::npos) << error();
  write({{0, 0}, {0, 1}, {1, 1}, {0, -1}});
  EXPECT_NE(error().find("line 5: frame 0 among frame 1's rows: every frame has 2 rows"), std::string::npos)
      << error();
}

TEST(LabelMaps, ReadsThePixelOfTheSide) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "left");
  std::filesystem::create_directories(dir.path() / "right");
  cv::Mat l(240, 320, CV_8UC1, cv::Scalar(0)), r(240, 320, CV_8UC1, cv::Scalar(0));
  l.at<uint8_t>(10, 20) = 1;
  r.at<uint8_t>(10, 20) = 3;
  cv::imwrite((dir.path() / "left" / "000004.png").string(), l);
  cv::imwrite((dir.path() / "right" / "000004.png").string(), r);
  LabelMaps m(dir.path(), {320, 240});
  EXPECT_EQ(m.label(4, track::Side::kLeft, {20, 10}), 1);
  EXPECT_EQ(m.label(4, track::Side::kRight, {20, 10}), 3);
  EXPECT_EQ(m.label(4, track::Side::kRight, {21, 10}), 0);
  EXPECT_EQ(m.label(4, track::Side::kLeft, {-1, 10}), 0);  // outside: background
  try {
    m.label(5, track::Side::kLeft, {0, 0});
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000005.png' is missing"), std::string::npos) << e.what();
  }
  LabelMaps wrong(dir.path(), {640, 480});
  EXPECT_THROW(wrong.label(4, track::Side::kLeft, {0, 0}), io::InputError);
  EXPECT_THROW(LabelMaps(dir.path() / "none", {320, 240}), io::InputError);
}

}  // namespace
}  // namespace headtrack::eval
