// `headtrack record` end to end: exit codes, messages, --force, nothing half-written.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "io_test_util.hpp"

namespace headtrack::io::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

headtrack::test::CommandResult record(const std::string& args) {
  return headtrack::test::run_command(q(headtrack::test::headtrack_binary()) + " record " + args);
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class RecordCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    src_ = tmp_.path() / "src";
    frames_ = random_frames(5, cv::Size(24, 16));
    RecordingWriter writer(src_, cv::Size(24, 16), 60, "test");
    for (size_t i = 0; i < 5; ++i) writer.write(frames_.left[i], frames_.right[i], frames_.info[i]);
    std::ofstream(writer.staging_dir() / "calib.yml") << "%YAML:1.0\n---\nimage_width: 24\n";
    std::ofstream(writer.staging_dir() / "truth.csv") << "frame_id,x\n";
    fs::create_directory(writer.staging_dir() / "labels");
    writer.finish();
  }

  void expect_equal_to_source(const fs::path& dir, size_t count) {
    const StereoFrames back = read_all(*open_source(dir.string()));
    ASSERT_EQ(back.left.size(), count);
    for (size_t i = 0; i < count; ++i) {
      EXPECT_TRUE(equal(back.left[i], frames_.left[i])) << i;
      EXPECT_TRUE(equal(back.right[i], frames_.right[i])) << i;
      EXPECT_EQ(back.info[i].frame_id, frames_.info[i].frame_id);
      EXPECT_EQ(back.info[i].right_timestamp_ns, frames_.info[i].right_timestamp_ns);
    }
  }

  headtrack::test::TempDir tmp_;
  fs::path src_;
  StereoFrames frames_;
};

TEST_F(RecordCommand, CopiesARecordingWithItsCalibrationAndTruth) {
  const fs::path out = tmp_.path() / "out";
  const auto r = record("--input " + q(src_) + " --out " + q(out));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + out.string() + ": 5 frames of 24x16 at 60 fps"));
  EXPECT_THAT(r.output, Not(HasSubstr("\r")));  // no progress line: stderr is not a terminal here
  expect_equal_to_source(out, 5);
  EXPECT_EQ(read_meta(out).source, "recording:" + src_.string() + ", recorded from test");
  EXPECT_EQ(read_text(out / "calib.yml"), read_text(src_ / "calib.yml"));
  EXPECT_TRUE(fs::exists(out / "truth.csv"));
  EXPECT_TRUE(fs::is_directory(out / "labels"));
}

TEST_F(RecordCommand, FramesLimitsTheCopyAndDropsPerFrameTruth) {
  const fs::path out = tmp_.path() / "out";
  const auto r = record("--input " + q(src_) + " --out " + q(out) + " --frames 2");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_equal_to_source(out, 2);
  EXPECT_TRUE(fs::exists(out / "calib.yml"));
  EXPECT_FALSE(fs::exists(out / "truth.csv"));
  EXPECT_THAT(r.output, HasSubstr("truth.csv and labels/"));
  EXPECT_NE(record("--input " + q(src_) + " --out " + q(tmp_.path() / "o2") + " --frames 0").status, 0);
}

TEST_F(RecordCommand, RefusesAnExistingOutputUnlessForced) {
  const fs::path out = tmp_.path() / "out";
  ASSERT_EQ(record("--input " + q(src_) + " --out " + q(out) + " --frames 1").status, 0);
  const auto refused = record("--input " + q(src_) + " --out " + q(out));
  EXPECT_EQ(refused.status, 1);
  EXPECT_THAT(refused.output, HasSubstr("headtrack: error: --out " + out.string() + " already exists"));
  EXPECT_THAT(refused.output, HasSubstr("--force"));
  EXPECT_EQ(read_meta(out).frame_count, 1);  // untouched

  const auto forced = record("--input " + q(src_) + " --out " + q(out) + " --force");
  ASSERT_EQ(forced.status, 0) << forced.output;
  expect_equal_to_source(out, 5);
  EXPECT_EQ(entries(tmp_.path()), (std::vector<std::string>{"out", "src"}));

  // --force replaces recordings only, never an unrelated folder.
  const fs::path docs = tmp_.path() / "docs";
  fs::create_directory(docs);
  std::ofstream(docs / "keep.txt") << "keep";
  const auto wiped = record("--input " + q(src_) + " --out " + q(docs) + " --force");
  EXPECT_EQ(wiped.status, 1);
  EXPECT_THAT(wiped.output, HasSubstr("is not a recording"));
  EXPECT_EQ(read_text(docs / "keep.txt"), "keep");
}

TEST_F(RecordCommand, ABadFrameMidwayLeavesTheOldOutputAndNoTemporaryFolder) {
  const fs::path out = tmp_.path() / "out";
  ASSERT_EQ(record("--input " + q(src_) + " --out " + q(out) + " --frames 2").status, 0);
  const fs::path bad = src_ / "right" / "000003.png";
  std::ofstream(bad, std::ios::trunc) << "not a png";
  const auto r = record("--input " + q(src_) + " --out " + q(out) + " --force");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("headtrack: error: " + bad.string() + ": cannot decode"));
  expect_equal_to_source(out, 2);  // the old output, as it was
  EXPECT_EQ(entries(tmp_.path()), (std::vector<std::string>{"out", "src"}));
  // Without an old output there is no output at all.
  const auto fresh = record("--input " + q(src_) + " --out " + q(tmp_.path() / "fresh"));
  EXPECT_EQ(fresh.status, 1);
  EXPECT_FALSE(fs::exists(tmp_.path() / "fresh"));
  EXPECT_EQ(entries(tmp_.path()), (std::vector<std::string>{"out", "src"}));
}

TEST_F(RecordCommand, BadArgumentsAreNamed) {
  const fs::path out = tmp_.path() / "out";
  auto r = record("--input camera:0 --out " + q(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("unknown source type 'camera:'"));
  r = record("--input " + q(tmp_.path() / "nothing") + " --out " + q(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr((tmp_.path() / "nothing").string() + " does not exist"));
  r = record("--input 'video:" + (tmp_.path() / "a.mp4").string() + ",b.mp4' --out " + q(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr((tmp_.path() / "a.mp4").string() + ": no such video file"));
  r = record("--input " + q(src_) + " --out " + q(tmp_.path() / "no" / "such" / "out"));
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("does not exist"));
  r = record("--out " + q(out));
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("--input"));
  EXPECT_FALSE(fs::exists(out));

  const auto help = record("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_THAT(help.output, HasSubstr("--force"));
  EXPECT_THAT(help.output, HasSubstr("--frames"));
}

TEST_F(RecordCommand, ShowsProgressOnATerminal) {
  // script(1) gives the command a pseudo-terminal; stderr is then a tty and the progress line appears.
  if (headtrack::test::run_command("command -v script").status != 0)
    HEADTRACK_MISSING() << "script(1) not installed";
  const fs::path out = tmp_.path() / "out";
  const std::string command =
      q(headtrack::test::headtrack_binary()) + " record --input " + q(src_) + " --out " + q(out);
  const auto r = headtrack::test::run_command("script -qec \"" + command + "\" /dev/null");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("\rrecording " + out.string() + ": 5/5 frames (100%)"));
  expect_equal_to_source(out, 5);
}

TEST_F(RecordCommand, RecordsAPairOfVideosLosslessly) {
  std::vector<cv::Mat> left, right;
  for (int i = 0; i < 4; ++i) {
    left.push_back(frames_.left[i].clone());
    right.push_back(frames_.right[i].clone());
  }
  for (auto [name, frames] : {std::pair{"l.mkv", &left}, std::pair{"r.mkv", &right}}) {
    cv::VideoWriter writer((tmp_.path() / name).string(), cv::CAP_FFMPEG,
                           cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 20, cv::Size(24, 16), false);
    ASSERT_TRUE(writer.isOpened());
    for (const cv::Mat& f : *frames) writer.write(f);
  }
  const fs::path out = tmp_.path() / "out";
  const auto r = record("--input 'video:" + (tmp_.path() / "l.mkv").string() + "," +
                        (tmp_.path() / "r.mkv").string() + "' --out " + q(out));
  ASSERT_EQ(r.status, 0) << r.output;
  const StereoFrames back = read_all(*open_source(out.string()));
  ASSERT_EQ(back.left.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(equal(back.left[i], left[i])) << i;
    EXPECT_TRUE(equal(back.right[i], right[i])) << i;
    EXPECT_EQ(back.info[i].left_timestamp_ns, static_cast<int64_t>(i) * 50'000'000);
  }
  EXPECT_DOUBLE_EQ(read_meta(out).fps, 20);
}

}  // namespace
}  // namespace headtrack::io::test
