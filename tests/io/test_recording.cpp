// The recording folder: writer and reader round trip, atomic replacement, and every bad input.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.hpp"

namespace headtrack::io::test {
namespace {

using ::testing::HasSubstr;

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Recording, RoundTripIsBitExact) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames frames = random_frames(6, cv::Size(37, 23));  // odd sizes on purpose
  write_recording(dir, frames, 123.5, "video:a b.mp4,c:d.mp4");

  const RecordingMeta meta = read_meta(dir);
  EXPECT_EQ(meta.size, cv::Size(37, 23));
  EXPECT_DOUBLE_EQ(meta.fps, 123.5);
  EXPECT_EQ(meta.frame_count, 6);
  EXPECT_EQ(meta.source, "video:a b.mp4,c:d.mp4");

  auto source = open_source(dir.string());
  EXPECT_EQ(source->size(), cv::Size(37, 23));
  EXPECT_DOUBLE_EQ(source->fps(), 123.5);
  EXPECT_EQ(source->frame_count(), 6);
  EXPECT_EQ(source->describe(), "recording:" + dir.string());
  const StereoFrames back = read_all(*source);
  ASSERT_EQ(back.left.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(equal(back.left[i], frames.left[i])) << "left frame " << i;
    EXPECT_TRUE(equal(back.right[i], frames.right[i])) << "right frame " << i;
    EXPECT_EQ(back.info[i].frame_id, frames.info[i].frame_id);
    EXPECT_EQ(back.info[i].left_timestamp_ns, frames.info[i].left_timestamp_ns);
    EXPECT_EQ(back.info[i].right_timestamp_ns, frames.info[i].right_timestamp_ns);
  }
  // The frames are plain PNGs any OpenCV program reads.
  EXPECT_TRUE(
      equal(cv::imread((dir / "left" / "000003.png").string(), cv::IMREAD_UNCHANGED), frames.left[3]));
  EXPECT_THAT(read_text(dir / "timestamps.csv"), HasSubstr("frame_id,left_ns,right_ns\n0,"));
  // Nothing but the recording in the parent folder: the temporary folder was renamed, not copied.
  EXPECT_EQ(entries(tmp.path()), std::vector<std::string>{"rec"});
}

// The PGM frame format (frame_format: pgm, version 2): the same frames and timestamps as PNG, as plain
// binary PGM files any OpenCV program reads; PNG recordings keep version 1 and no frame_format.
TEST(Recording, PgmRoundTripIsBitExactAndSaysItsFormat) {
  headtrack::test::TempDir tmp;
  const StereoFrames frames = random_frames(5, cv::Size(37, 23));
  for (const FrameFormat format : {FrameFormat::kPng, FrameFormat::kPgm}) {
    const fs::path dir = tmp.path() / frame_format_name(format);
    RecordingWriter writer(dir, cv::Size(37, 23), 60, "test", false, format);
    for (size_t i = 0; i < 5; ++i) writer.write(frames.left[i], frames.right[i], frames.info[i]);
    writer.finish();
    EXPECT_EQ(read_meta(dir).frame_format, format);
    const std::string meta = read_text(dir / "meta.yml");
    const std::string other = format == FrameFormat::kPgm ? "png" : "pgm";
    EXPECT_TRUE(fs::exists(dir / "left" / ("000004." + std::string(frame_format_name(format)))));
    EXPECT_FALSE(fs::exists(dir / "left" / ("000004." + other)));
    if (format == FrameFormat::kPng) {
      EXPECT_THAT(meta, HasSubstr("version: 1\n"));
      EXPECT_THAT(meta, ::testing::Not(HasSubstr("frame_format")));
    } else {
      EXPECT_THAT(meta, HasSubstr("version: 2\n"));
      EXPECT_THAT(meta, HasSubstr("frame_format: pgm"));
      const std::string pgm = read_text(dir / "right" / "000002.pgm");
      EXPECT_EQ(pgm.substr(0, 13), "P5\n37 23\n255\n");
      EXPECT_EQ(pgm.size(), 13u + 37u * 23u);
      EXPECT_TRUE(
          equal(cv::imread((dir / "right" / "000002.pgm").string(), cv::IMREAD_UNCHANGED), frames.right[2]));
    }
    const StereoFrames back = read_all(*open_source(dir.string()));
    ASSERT_EQ(back.left.size(), 5u);
    for (size_t i = 0; i < 5; ++i) {
      EXPECT_TRUE(equal(back.left[i], frames.left[i])) << frame_format_name(format) << " left " << i;
      EXPECT_TRUE(equal(back.right[i], frames.right[i])) << frame_format_name(format) << " right " << i;
      EXPECT_EQ(back.info[i].frame_id, frames.info[i].frame_id);
      EXPECT_EQ(back.info[i].right_timestamp_ns, frames.info[i].right_timestamp_ns);
    }
  }
  EXPECT_EQ(parse_frame_format("pgm"), FrameFormat::kPgm);
  EXPECT_EQ(parse_frame_format("png"), FrameFormat::kPng);
  EXPECT_EQ(parse_frame_format("PGM"), std::nullopt);
  EXPECT_EQ(parse_frame_format("tiff"), std::nullopt);
}

TEST(Recording, RecordingSpelledWithPrefixAndRewind) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames frames = random_frames(3, cv::Size(16, 8));
  write_recording(dir, frames);
  auto source = open_source("recording:" + dir.string());
  auto* recording = dynamic_cast<RecordingSource*>(source.get());
  ASSERT_NE(recording, nullptr);
  EXPECT_EQ(read_all(*recording).left.size(), 3u);
  recording->rewind();
  const StereoFrames again = read_all(*recording);
  ASSERT_EQ(again.left.size(), 3u);
  EXPECT_TRUE(equal(again.left[0], frames.left[0]));
  // describe() spells the source so that open_source() reopens it.
  EXPECT_EQ(open_source(source->describe())->frame_count(), 3);
}

TEST(Recording, ReadFillsCallerBuffersInPlace) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames frames = random_frames(3, cv::Size(20, 10));
  write_recording(dir, frames);
  RecordingSource source(dir);
  // Pooled buffers: headers over memory the caller owns; read() must write into that memory.
  std::vector<uint8_t> left_pool(200), right_pool(200);
  cv::Mat left(10, 20, CV_8UC1, left_pool.data()), right(10, 20, CV_8UC1, right_pool.data());
  FrameInfo info;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(source.read(left, right, info));
    EXPECT_EQ(left.data, left_pool.data());
    EXPECT_EQ(right.data, right_pool.data());
    EXPECT_TRUE(equal(left, frames.left[i]));
    EXPECT_TRUE(equal(right, frames.right[i]));
  }
  EXPECT_FALSE(source.read(left, right, info));
}

TEST(Recording, ExtraFilesInStagingAreCarriedIntoPlace) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames frames = random_frames(2, cv::Size(8, 8));
  {
    RecordingWriter writer(dir, cv::Size(8, 8), 30, "sim");
    EXPECT_NE(writer.staging_dir(), dir);
    EXPECT_EQ(writer.staging_dir().parent_path(), dir.parent_path());
    for (int i = 0; i < 2; ++i) writer.write(frames.left[i], frames.right[i], frames.info[i]);
    write_text(writer.staging_dir() / "truth.csv", "frame_id,x\n0,1\n1,2\n");
    fs::create_directory(writer.staging_dir() / "labels");
    cv::imwrite((writer.staging_dir() / "labels" / frame_file_name(0)).string(), frames.left[0]);
    EXPECT_FALSE(fs::exists(dir));  // nothing visible before finish()
    EXPECT_EQ(writer.frame_count(), 2);
    writer.finish();
  }
  EXPECT_EQ(read_text(dir / "truth.csv"), "frame_id,x\n0,1\n1,2\n");
  EXPECT_TRUE(fs::exists(dir / "labels" / "000000.png"));
  // The reader ignores the extra files.
  EXPECT_EQ(read_all(*open_source(dir.string())).left.size(), 2u);
}

TEST(Recording, WriterWithoutFinishLeavesNothing) {
  headtrack::test::TempDir tmp;
  const StereoFrames frames = random_frames(2, cv::Size(8, 8));
  {
    RecordingWriter writer(tmp.path() / "rec", cv::Size(8, 8), 30, "x");
    writer.write(frames.left[0], frames.right[0], frames.info[0]);
    EXPECT_TRUE(fs::is_directory(writer.staging_dir()));
  }
  EXPECT_TRUE(entries(tmp.path()).empty());
}

TEST(Recording, RefusesToOverwriteUnlessAsked) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames a = random_frames(2, cv::Size(8, 8), 1);
  const StereoFrames b = random_frames(3, cv::Size(12, 6), 2);
  write_recording(dir, a);
  EXPECT_THAT(input_error_of([&] { write_recording(dir, b); }), HasSubstr(dir.string() + " already exists"));
  EXPECT_EQ(read_meta(dir).frame_count, 2);

  write_recording(dir, b, 50, "b", /*overwrite=*/true);
  const StereoFrames back = read_all(*open_source(dir.string()));
  ASSERT_EQ(back.left.size(), 3u);
  EXPECT_TRUE(equal(back.left[2], b.left[2]));
  EXPECT_EQ(entries(tmp.path()), std::vector<std::string>{"rec"});  // the old one is gone, not parked
}

TEST(Recording, OverwriteOnlyReplacesARecordingOrAnEmptyFolder) {
  headtrack::test::TempDir tmp;
  const StereoFrames f = random_frames(1, cv::Size(8, 8));
  const fs::path precious = tmp.path() / "precious";
  fs::create_directory(precious);
  write_text(precious / "thesis.tex", "do not delete");
  EXPECT_THAT(input_error_of([&] { write_recording(precious, f, 30, "x", true); }),
              HasSubstr("is not a recording"));
  EXPECT_EQ(read_text(precious / "thesis.tex"), "do not delete");

  const fs::path file = tmp.path() / "file";
  write_text(file, "x");
  EXPECT_THAT(input_error_of([&] { write_recording(file, f, 30, "x", true); }), HasSubstr("is not a folder"));

  const fs::path empty = tmp.path() / "empty";
  fs::create_directory(empty);
  write_recording(empty, f, 30, "x", true);
  EXPECT_EQ(read_meta(empty).frame_count, 1);
}

TEST(Recording, FailureMidwayLeavesTheOldRecordingUntouched) {
  headtrack::test::TempDir tmp;
  const fs::path dir = tmp.path() / "rec";
  const StereoFrames old_frames = random_frames(2, cv::Size(8, 8), 1);
  write_recording(dir, old_frames);
  const StereoFrames fresh = random_frames(3, cv::Size(8, 8), 2);
  try {
    RecordingWriter writer(dir, cv::Size(8, 8), 30, "new", true);
    writer.write(fresh.left[0], fresh.right[0], fresh.info[0]);
    throw std::runtime_error("source failed");  // e.g. a corrupt frame in the source
  } catch (const std::runtime_error&) {
  }
  const StereoFrames back = read_all(*open_source(dir.string()));
  ASSERT_EQ(back.left.size(), 2u);
  EXPECT_TRUE(equal(back.left[1], old_frames.left[1]));
  EXPECT_EQ(entries(tmp.path()), std::vector<std::string>{"rec"});
}

TEST(Recording, WriterRejectsBadArguments) {
  headtrack::test::TempDir tmp;
  EXPECT_THAT(
      input_error_of([&] { RecordingWriter w(tmp.path() / "no" / "such" / "rec", cv::Size(8, 8), 30, "x"); }),
      HasSubstr("does not exist"));
  EXPECT_THAT(input_error_of([&] { RecordingWriter w(tmp.path() / "rec", cv::Size(8, 8), 0, "x"); }),
              HasSubstr("frame rate"));
  RecordingWriter writer(tmp.path() / "rec", cv::Size(8, 8), 30, "x");
  const cv::Mat good(8, 8, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(writer.write(cv::Mat(8, 9, CV_8UC1), good, {}), std::invalid_argument);
  EXPECT_THROW(writer.write(good, cv::Mat(8, 8, CV_8UC3), {}), std::invalid_argument);
}

// ----- bad recordings: each a clear InputError naming the file -----

class BadRecording : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tmp_.path() / "rec";
    frames_ = random_frames(4, cv::Size(16, 12));
    write_recording(dir_, frames_);
  }
  std::string open_error() {
    return input_error_of([&] { open_source(dir_.string()); });
  }
  std::string read_error() {
    auto source = open_source(dir_.string());
    return input_error_of([&] { read_all(*source); });
  }

  headtrack::test::TempDir tmp_;
  fs::path dir_;
  StereoFrames frames_;
};

TEST_F(BadRecording, MissingFrame) {
  fs::remove(dir_ / "right" / "000002.png");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "right" / "000002.png").string() + ": missing frame"));
}

TEST_F(BadRecording, ExtraFrame) {
  cv::imwrite((dir_ / "left" / "000004.png").string(), frames_.left[0]);
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "left" / "000004.png").string() + ": unexpected frame file"));
}

TEST_F(BadRecording, FrameOfTheWrongSize) {
  cv::imwrite((dir_ / "left" / "000001.png").string(), cv::Mat(12, 17, CV_8UC1, cv::Scalar(9)));
  EXPECT_THAT(read_error(), HasSubstr((dir_ / "left" / "000001.png").string() + ": frame is 17x12"));
}

TEST_F(BadRecording, LeftAndRightOfDifferentSizes) {
  // meta.yml agrees with the right frames, the left ones are larger.
  for (int i = 0; i < 4; ++i) {
    cv::imwrite((dir_ / "left" / frame_file_name(i)).string(), cv::Mat(24, 32, CV_8UC1, cv::Scalar(1)));
  }
  const std::string message = read_error();
  EXPECT_THAT(message, HasSubstr((dir_ / "left" / "000000.png").string()));
  EXPECT_THAT(message, HasSubstr("32x24"));
  EXPECT_THAT(message, HasSubstr("16x12"));
}

TEST_F(BadRecording, ColourFrame) {
  cv::imwrite((dir_ / "right" / "000000.png").string(), cv::Mat(12, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_THAT(read_error(), HasSubstr((dir_ / "right" / "000000.png").string() + ": not an 8-bit grayscale"));
}

TEST_F(BadRecording, TruncatedFrame) {
  const fs::path file = dir_ / "left" / "000003.png";
  const std::string png = read_text(file);
  write_text(file, png.substr(0, 20));
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": cannot decode"));
}

TEST_F(BadRecording, CorruptMetaYml) {
  write_text(dir_ / "meta.yml", "%YAML:1.0\nwidth: [16,\n  height: {{{ 12\n");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string()));
  write_text(dir_ / "meta.yml", "\x01\x02garbage\xff\n");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string()));
}

TEST_F(BadRecording, MetaYmlMissingAKey) {
  write_text(dir_ / "meta.yml", "%YAML:1.0\n---\nwidth: 16\nheight: 12\nframe_count: 4\n");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string() + ": missing 'fps'"));
}

TEST_F(BadRecording, MetaYmlWithABadValue) {
  write_text(dir_ / "meta.yml", "%YAML:1.0\n---\nwidth: sixteen\nheight: 12\nfps: 30\nframe_count: 4\n");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string() + ": 'width' is not a number"));
  write_text(dir_ / "meta.yml", "%YAML:1.0\n---\nwidth: 16\nheight: 12\nfps: -1\nframe_count: 4\n");
  EXPECT_THAT(open_error(), HasSubstr("'fps' = -1 is outside"));
}

TEST_F(BadRecording, MetaYmlMissing) {
  fs::remove(dir_ / "meta.yml");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string() + ": missing"));
}

TEST_F(BadRecording, MetaCountDisagreesWithTheFrames) {
  std::string meta = read_text(dir_ / "meta.yml");
  meta.replace(meta.find("frame_count: 4"), 14, "frame_count: 5");
  write_text(dir_ / "meta.yml", meta);
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "left" / "000004.png").string() + ": missing frame"));
}

TEST_F(BadRecording, TimestampsWithTheWrongRowCount) {
  std::string csv = read_text(dir_ / "timestamps.csv");
  csv.erase(csv.rfind('\n', csv.size() - 2) + 1);  // drop the last row
  write_text(dir_ / "timestamps.csv", csv);
  const std::string message = open_error();
  EXPECT_THAT(message, HasSubstr((dir_ / "timestamps.csv").string() + ": 3 rows"));
  EXPECT_THAT(message, HasSubstr("4 frames"));
}

TEST_F(BadRecording, TimestampsWithABadRow) {
  std::string csv = read_text(dir_ / "timestamps.csv");
  csv += "5,abc,7\n";
  write_text(dir_ / "timestamps.csv", csv);
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "timestamps.csv").string() + " line 6"));
  write_text(dir_ / "timestamps.csv", "id,l,r\n");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "timestamps.csv").string() + ": first line"));
}

TEST_F(BadRecording, TimestampsMissing) {
  fs::remove(dir_ / "timestamps.csv");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "timestamps.csv").string() + ": no such file"));
}

TEST_F(BadRecording, FramesFolderMissing) {
  fs::remove_all(dir_ / "left");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "left").string() + ": missing folder"));
}

// A PGM recording is as strict as a PNG one: its meta.yml, its files, each frame.
class BadPgmRecording : public BadRecording {
 protected:
  void SetUp() override {
    dir_ = tmp_.path() / "rec";
    frames_ = random_frames(4, cv::Size(16, 12));
    RecordingWriter writer(dir_, cv::Size(16, 12), 30, "test", false, FrameFormat::kPgm);
    for (size_t i = 0; i < 4; ++i) writer.write(frames_.left[i], frames_.right[i], frames_.info[i]);
    writer.finish();
  }
  void edit_meta(const std::string& from, const std::string& to) {
    std::string meta = read_text(dir_ / "meta.yml");
    const size_t at = meta.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    meta.replace(at, from.size(), to);
    write_text(dir_ / "meta.yml", meta);
  }
};

TEST_F(BadPgmRecording, MissingExtraAndForeignFrameFiles) {
  // A PNG of the same number is not a frame of a PGM recording (other extensions are left alone).
  cv::imwrite((dir_ / "left" / "000001.png").string(), frames_.left[1]);
  fs::remove(dir_ / "left" / "000001.pgm");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "left" / "000001.pgm").string() + ": missing frame"));
  cv::imwrite((dir_ / "left" / "000001.pgm").string(), frames_.left[1]);
  EXPECT_EQ(read_all(*open_source(dir_.string())).left.size(), 4u);
  cv::imwrite((dir_ / "right" / "000004.pgm").string(), frames_.left[0]);
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "right" / "000004.pgm").string() + ": unexpected frame file"));
}

TEST_F(BadPgmRecording, TruncatedBadHeaderWrongSizeAndColourFrames) {
  const fs::path file = dir_ / "left" / "000003.pgm";
  const std::string pgm = read_text(file);
  write_text(file, pgm.substr(0, pgm.size() - 1));
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": cannot decode"));
  write_text(file, pgm.substr(0, 6));
  EXPECT_THAT(read_error(), HasSubstr(file.string()));
  write_text(file, "P5\n16 12\n65535\n" + pgm.substr(13) + pgm.substr(13));
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": not an 8-bit grayscale"));
  write_text(file, "P5\nsixteen 12\n255\n" + pgm.substr(13));
  EXPECT_THAT(read_error(), HasSubstr(file.string()));
  write_text(file, "");
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": cannot decode the image: empty file"));
  cv::imwrite(file.string(), cv::Mat(12, 17, CV_8UC1, cv::Scalar(9)));
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": frame is 17x12"));
  cv::imwrite((dir_ / "left" / "000002.ppm").string(), cv::Mat(12, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
  fs::rename(dir_ / "left" / "000002.ppm", file);
  EXPECT_THAT(read_error(), HasSubstr(file.string() + ": not an 8-bit grayscale"));
}

TEST_F(BadPgmRecording, MetaYmlFrameFormatAndVersion) {
  edit_meta("frame_format: pgm", "frame_format: tiff");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string() + ": 'frame_format' is 'tiff'"));
  edit_meta("frame_format: tiff", "frame_format: 3");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "meta.yml").string()));
  edit_meta("frame_format: 3", "");
  EXPECT_THAT(open_error(), HasSubstr("version 2 needs 'frame_format'"));
  edit_meta("version: 2", "version: 1");
  EXPECT_THAT(open_error(), HasSubstr((dir_ / "left" / "000000.png").string() + ": missing frame"));
  std::string meta = read_text(dir_ / "meta.yml");
  write_text(dir_ / "meta.yml", meta + "frame_format: pgm\n");
  EXPECT_THAT(open_error(), HasSubstr("'frame_format' needs version 2"));
  edit_meta("version: 1", "version: 3");
  EXPECT_THAT(open_error(), HasSubstr("recording format version 3, this headtrack reads 1 to 2"));
  edit_meta("version: 3", "version: 2");
  EXPECT_EQ(read_all(*open_source(dir_.string())).left.size(), 4u);
}

}  // namespace
}  // namespace headtrack::io::test
