// The file sources behind open_source(): video:, sbs:, images:, and how the spelling is parsed.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io_test_util.hpp"

namespace headtrack::io::test {
namespace {

using ::testing::HasSubstr;

// Smooth, textured frames (FFV1 is lossless, so any content would do; these also survive a viewer).
std::vector<cv::Mat> pattern_frames(int count, cv::Size size, int salt) {
  std::vector<cv::Mat> frames;
  for (int i = 0; i < count; ++i) {
    cv::Mat f(size, CV_8UC1);
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        f.at<uint8_t>(y, x) =
            static_cast<uint8_t>((x * 7 + y * 3 + i * 11 + salt * 53 + (x * y) % 17) & 0xff);
      }
    }
    frames.push_back(f);
  }
  return frames;
}

// A lossless gray FFV1 video in .mkv.
void write_video(const fs::path& file, const std::vector<cv::Mat>& frames, double fps) {
  cv::VideoWriter writer(file.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps,
                         frames.at(0).size(), false);
  ASSERT_TRUE(writer.isOpened()) << "cannot write " << file;
  for (const cv::Mat& f : frames) writer.write(f);
}

TEST(VideoSource, PairOfLosslessVideosReadsBackExactly) {
  headtrack::test::TempDir tmp;
  const auto left = pattern_frames(7, cv::Size(64, 48), 1);
  const auto right = pattern_frames(7, cv::Size(64, 48), 2);
  write_video(tmp.path() / "l.mkv", left, 25);
  write_video(tmp.path() / "r.mkv", right, 25);

  const std::string spec = "video:" + (tmp.path() / "l.mkv").string() + "," + (tmp.path() / "r.mkv").string();
  auto source = open_source(spec);
  EXPECT_EQ(source->size(), cv::Size(64, 48));
  EXPECT_DOUBLE_EQ(source->fps(), 25);
  EXPECT_EQ(source->describe(), spec);
  const StereoFrames back = read_all(*source);
  ASSERT_EQ(back.left.size(), 7u);
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_TRUE(equal(back.left[i], left[i])) << "left frame " << i;
    EXPECT_TRUE(equal(back.right[i], right[i])) << "right frame " << i;
    EXPECT_EQ(back.info[i].frame_id, static_cast<int64_t>(i));
    EXPECT_EQ(back.info[i].left_timestamp_ns, static_cast<int64_t>(i) * 40'000'000);
    EXPECT_EQ(back.info[i].right_timestamp_ns, back.info[i].left_timestamp_ns);
  }
}

TEST(VideoSource, FillsPooledBuffersInPlaceAndHonoursAnFpsOverride) {
  headtrack::test::TempDir tmp;
  const auto frames = pattern_frames(3, cv::Size(32, 16), 3);
  write_video(tmp.path() / "v.mkv", frames, 30);
  const std::string file = (tmp.path() / "v.mkv").string();
  SourceOptions options;
  options.fps = 200;
  auto source = open_source("video:" + file + "," + file, options);
  EXPECT_DOUBLE_EQ(source->fps(), 200);
  std::vector<uint8_t> pool_l(32 * 16), pool_r(32 * 16);
  cv::Mat l(16, 32, CV_8UC1, pool_l.data()), r(16, 32, CV_8UC1, pool_r.data());
  FrameInfo info;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(source->read(l, r, info));
    EXPECT_EQ(l.data, pool_l.data());
    EXPECT_EQ(r.data, pool_r.data());
    EXPECT_TRUE(equal(l, frames[i]));
    EXPECT_EQ(info.left_timestamp_ns, i * 5'000'000);
  }
  EXPECT_FALSE(source->read(l, r, info));
}

TEST(VideoSource, SizesMustMatch) {
  headtrack::test::TempDir tmp;
  write_video(tmp.path() / "a.mkv", pattern_frames(2, cv::Size(32, 16), 0), 30);
  write_video(tmp.path() / "b.mkv", pattern_frames(2, cv::Size(48, 16), 0), 30);
  const std::string message = input_error_of([&] {
    open_source("video:" + (tmp.path() / "a.mkv").string() + "," + (tmp.path() / "b.mkv").string());
  });
  EXPECT_THAT(message, HasSubstr("sizes differ"));
  EXPECT_THAT(message, HasSubstr((tmp.path() / "a.mkv").string() + " is 32x16"));
  EXPECT_THAT(message, HasSubstr((tmp.path() / "b.mkv").string() + " is 48x16"));
}

TEST(VideoSource, FrameRatesMustMatchUnlessOneIsGiven) {
  headtrack::test::TempDir tmp;
  write_video(tmp.path() / "a.mkv", pattern_frames(2, cv::Size(32, 16), 0), 25);
  write_video(tmp.path() / "b.mkv", pattern_frames(2, cv::Size(32, 16), 1), 30);
  const std::string spec = "video:" + (tmp.path() / "a.mkv").string() + "," + (tmp.path() / "b.mkv").string();
  EXPECT_THAT(input_error_of([&] { open_source(spec); }), HasSubstr("frame rates differ"));
  SourceOptions options;
  options.fps = 30;
  EXPECT_EQ(read_all(*open_source(spec, options)).left.size(), 2u);
}

TEST(VideoSource, MissingOrBadFilesAreNamed) {
  headtrack::test::TempDir tmp;
  write_video(tmp.path() / "a.mkv", pattern_frames(2, cv::Size(32, 16), 0), 30);
  const std::string a = (tmp.path() / "a.mkv").string();
  const std::string missing = (tmp.path() / "missing.mp4").string();
  EXPECT_THAT(input_error_of([&] { open_source("video:" + a + "," + missing); }),
              HasSubstr(missing + ": no such video file"));
  const fs::path junk = tmp.path() / "junk.mp4";
  std::ofstream(junk) << "this is not a video";
  EXPECT_THAT(input_error_of([&] { open_source("video:" + junk.string() + "," + a); }),
              HasSubstr(junk.string() + ": cannot open as a video"));
  EXPECT_THAT(input_error_of([&] { open_source("video:" + a); }), HasSubstr("expected video:LEFT,RIGHT"));
  EXPECT_THAT(input_error_of([&] { open_source("sbs:" + missing); }),
              HasSubstr(missing + ": no such video file"));
}

TEST(SideBySideSource, SplitsLeftAndRightHalves) {
  headtrack::test::TempDir tmp;
  const auto left = pattern_frames(4, cv::Size(40, 30), 4);
  const auto right = pattern_frames(4, cv::Size(40, 30), 5);
  std::vector<cv::Mat> joined;
  for (size_t i = 0; i < left.size(); ++i) {
    cv::Mat j;
    cv::hconcat(left[i], right[i], j);
    joined.push_back(j);
  }
  write_video(tmp.path() / "sbs.mkv", joined, 50);
  auto source = open_source("sbs:" + (tmp.path() / "sbs.mkv").string());
  EXPECT_EQ(source->size(), cv::Size(40, 30));
  EXPECT_DOUBLE_EQ(source->fps(), 50);
  const StereoFrames back = read_all(*source);
  ASSERT_EQ(back.left.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(equal(back.left[i], left[i])) << "left half " << i;
    EXPECT_TRUE(equal(back.right[i], right[i])) << "right half " << i;
    EXPECT_EQ(back.info[i].left_timestamp_ns, static_cast<int64_t>(i) * 20'000'000);
  }
}

TEST(SideBySideSource, OddWidthIsAnError) {
  headtrack::test::TempDir tmp;
  // OpenCV's FFmpeg writer rounds odd widths down; its own MJPEG writer keeps them.
  const fs::path file = tmp.path() / "odd.avi";
  {
    cv::VideoWriter writer(file.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           30, cv::Size(41, 30), true);
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 2; ++i) writer.write(cv::Mat(30, 41, CV_8UC3, cv::Scalar(10, 20, 30)));
  }
  EXPECT_THAT(input_error_of([&] { open_source("sbs:" + file.string()); }),
              HasSubstr(file.string() + ": width 41 is odd"));
}

TEST(ImageSource, TwoFoldersSortedByName) {
  headtrack::test::TempDir tmp;
  fs::create_directories(tmp.path() / "L");
  fs::create_directories(tmp.path() / "R");
  const auto left = pattern_frames(3, cv::Size(20, 10), 6);
  const auto right = pattern_frames(3, cv::Size(20, 10), 7);
  // Written out of order, one as colour: sorted by name, converted to gray.
  const char* names[] = {"b.png", "c.pgm", "a.png"};
  const int order[] = {1, 2, 0};
  for (int k = 0; k < 3; ++k) {
    cv::imwrite((tmp.path() / "L" / names[k]).string(), left[order[k]]);
    cv::Mat colour;
    cv::cvtColor(right[order[k]], colour, cv::COLOR_GRAY2BGR);
    cv::imwrite((tmp.path() / "R" / names[k]).string(), k == 0 ? colour : right[order[k]]);
  }
  std::ofstream(tmp.path() / "L" / "notes.txt") << "not an image";
  std::ofstream(tmp.path() / "R" / "notes.txt") << "not an image";

  auto source = open_source("images:" + (tmp.path() / "L").string() + "," + (tmp.path() / "R").string());
  EXPECT_EQ(source->size(), cv::Size(20, 10));
  EXPECT_EQ(source->frame_count(), 3);
  EXPECT_DOUBLE_EQ(source->fps(), kDefaultImageFps);
  const StereoFrames back = read_all(*source);
  ASSERT_EQ(back.left.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(equal(back.left[i], left[i])) << i;
    EXPECT_TRUE(equal(back.right[i], right[i])) << i;
    EXPECT_EQ(back.info[i].left_timestamp_ns, std::llround(static_cast<double>(i) * 1e9 / kDefaultImageFps));
  }
}

TEST(ImageSource, PrintfPatternsFromZeroOrOne) {
  headtrack::test::TempDir tmp;
  const auto frames = pattern_frames(4, cv::Size(8, 6), 8);
  for (int i = 0; i < 4; ++i) {
    cv::imwrite((tmp.path() / cv::format("left_%03d.png", i + 1)).string(), frames[i]);  // from 1
    cv::imwrite((tmp.path() / cv::format("right%d.png", i)).string(), frames[3 - i]);    // from 0
  }
  const std::string spec =
      "images:" + (tmp.path() / "left_%03d.png").string() + "," + (tmp.path() / "right%d.png").string();
  const StereoFrames back = read_all(*open_source(spec));
  ASSERT_EQ(back.left.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(equal(back.left[i], frames[i]));
    EXPECT_TRUE(equal(back.right[i], frames[3 - i]));
  }
}

TEST(ImageSource, BadInputsAreNamed) {
  headtrack::test::TempDir tmp;
  const fs::path L = tmp.path() / "L", R = tmp.path() / "R";
  fs::create_directories(L);
  fs::create_directories(R);
  cv::imwrite((L / "0.png").string(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(1)));
  cv::imwrite((L / "1.png").string(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(1)));
  cv::imwrite((R / "0.png").string(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(1)));
  const std::string both = "images:" + L.string() + "," + R.string();
  EXPECT_THAT(input_error_of([&] { open_source(both); }), HasSubstr("image counts differ"));

  cv::imwrite((R / "1.png").string(),
              cv::Mat(10, 21, CV_8UC1, cv::Scalar(1)));  // a later frame of another size
  auto source = open_source(both);
  cv::Mat l, r;
  FrameInfo info;
  EXPECT_TRUE(source->read(l, r, info));
  EXPECT_THAT(input_error_of([&] { source->read(l, r, info); }),
              HasSubstr((R / "1.png").string() + ": image is 21x10"));

  cv::imwrite((R / "0.png").string(), cv::Mat(11, 20, CV_8UC1, cv::Scalar(1)));  // the first pair differs
  EXPECT_THAT(input_error_of([&] { open_source(both); }), HasSubstr("image sizes differ"));

  const fs::path nowhere = tmp.path() / "nowhere";
  EXPECT_THAT(input_error_of([&] { open_source("images:" + nowhere.string() + "," + R.string()); }),
              HasSubstr(nowhere.string() + ": no such folder"));
  EXPECT_THAT(input_error_of(
                  [&] { open_source("images:" + (tmp.path() / "x%d_%d.png").string() + "," + R.string()); }),
              HasSubstr("more than one %"));
  EXPECT_THAT(
      input_error_of([&] { open_source("images:" + (tmp.path() / "x%s.png").string() + "," + R.string()); }),
      HasSubstr("integer conversion"));
  EXPECT_THAT(input_error_of(
                  [&] { open_source("images:" + (tmp.path() / "x%04d.png").string() + "," + R.string()); }),
              HasSubstr("no file matches"));
  fs::create_directories(tmp.path() / "empty");
  EXPECT_THAT(
      input_error_of([&] { open_source("images:" + (tmp.path() / "empty").string() + "," + R.string()); }),
      HasSubstr("no image files"));
  std::ofstream(L / "2.png") << "not a png";
  std::ofstream(R / "2.png") << "not a png";
  cv::imwrite((R / "0.png").string(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(1)));
  cv::imwrite((R / "1.png").string(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(1)));
  auto corrupt = open_source(both);
  EXPECT_THAT(input_error_of([&] { read_all(*corrupt); }),
              HasSubstr((L / "2.png").string() + ": cannot decode"));
}

TEST(OpenSource, SpellingErrorsAreNamed) {
  headtrack::test::TempDir tmp;
  EXPECT_THAT(input_error_of([&] { open_source("camera:0"); }), HasSubstr("unknown source type 'camera:'"));
  const std::string missing = (tmp.path() / "no-such-recording").string();
  EXPECT_THAT(input_error_of([&] { open_source(missing); }), HasSubstr(missing + " does not exist"));
  const fs::path file = tmp.path() / "clip.mp4";
  std::ofstream(file) << "x";
  EXPECT_THAT(input_error_of([&] { open_source(file.string()); }),
              HasSubstr("is a file, not a recording folder"));
  EXPECT_THAT(input_error_of([&] { open_source(tmp.path().string()); }), HasSubstr("meta.yml: missing"));
  EXPECT_THAT(input_error_of([&] { open_source(""); }), HasSubstr("empty source"));
}

TEST(OpenSource, CameraSpellingsAreNotFileSources) {
  // io opens files only; camera inputs go through stages/input and the backend registry.
  EXPECT_THROW(open_source("aravis:a,b"), UnknownSourceKind);
}

TEST(OpenSource, RealVideoFromTheSharedData) {
  const auto data = headtrack::test::data_dir();
  if (!data) HEADTRACK_MISSING() << headtrack::test::data_dir_hint();
  const fs::path franck = *data / "faces" / "video" / "franck.mp4";
  if (!fs::exists(franck))
    HEADTRACK_MISSING() << franck << " not found; " << headtrack::test::data_dir_hint();
  auto source = open_source("video:" + franck.string() + "," + franck.string());
  ASSERT_GT(source->size().area(), 0);
  EXPECT_GT(source->fps(), 0);
  EXPECT_GT(source->frame_count(), 10);
  cv::Mat l, r;
  FrameInfo info;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(source->read(l, r, info)) << "frame " << i;
    EXPECT_EQ(l.type(), CV_8UC1);
    EXPECT_EQ(l.size(), source->size());
    EXPECT_TRUE(equal(l, r));  // the same file on both sides decodes to the same frames
    EXPECT_EQ(info.frame_id, i);
    EXPECT_EQ(info.left_timestamp_ns, std::llround(i * 1e9 / source->fps()));
    double lo = 0, hi = 0;
    cv::minMaxLoc(l, &lo, &hi);
    EXPECT_GT(hi - lo, 50) << "frame " << i << " looks blank";
  }
}

}  // namespace
}  // namespace headtrack::io::test
