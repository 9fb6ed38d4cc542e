// The recording folder of DESIGN.md:
//   meta.yml        size, fps, frame count, source, frame format (OpenCV FileStorage)
//   left/NNNNNN.png, right/NNNNNN.png   lossless 8-bit grayscale frames, numbered 0, 1, 2, ...
//                   (or NNNNNN.pgm: binary PGM, P5, when meta.yml says frame_format: pgm)
//   timestamps.csv  frame_id,left_ns,right_ns (a header line, then one row per frame, in file order)
//   calib.yml       optional stereo calibration (stages/calib/stereo_calibration.hpp)
//   truth.csv       optional, written by the simulator
//   labels/         optional per-frame label maps, written by the simulator
// The optional files are carried along: the reader does not look at them.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/frame_source.hpp"

namespace headtrack::io {

// How the frames of a recording are stored, both lossless and readable by OpenCV and image viewers:
//   kPng  PNG at zlib level 1 (version 1 of the format; every recording before frame_format existed)
//   kPgm  binary PGM (P5, maxval 255): the pixels as they are, 1.5x the bytes of PNG on the simulator's
//         320x240 frames (1.7x at 640x480), decoded over 100x faster (bench/RESULTS.md, training time);
//         meta.yml has version 2 and frame_format: pgm
enum class FrameFormat { kPng, kPgm };

// "png", "pgm" (meta.yml's and the command line's spelling).
const char* frame_format_name(FrameFormat format);
// The format named `name`, or nullopt.
std::optional<FrameFormat> parse_frame_format(const std::string& name);
// The command line's spellings, for --help and messages: "png, pgm".
inline constexpr const char* kFrameFormatSpellings = "png, pgm";

struct RecordingMeta {
  cv::Size size;
  double fps = 0;
  int64_t frame_count = 0;
  std::string source;  // where the frames came from
  FrameFormat frame_format = FrameFormat::kPng;
};

// "000042.png" (or "000042.pgm"): the file name of frame `index` in left/, right/ (and labels/, always
// PNG, by the same rule).
std::string frame_file_name(int64_t index, FrameFormat format = FrameFormat::kPng);

// Reads meta.yml; throws InputError naming the file on anything missing or malformed.
RecordingMeta read_meta(const std::filesystem::path& dir);

// A recording folder read as a FrameSource. Opening checks meta.yml against the folder: every frame
// file present (and no extra ones), timestamps.csv with one well-formed row per frame. Reading checks
// each frame: decodable, 8-bit grayscale, of meta.yml's size. Every failure is an InputError naming
// the file.
class RecordingSource : public FrameSource {
 public:
  explicit RecordingSource(std::filesystem::path dir);
  ~RecordingSource() override;

  cv::Size size() const override { return meta_.size; }
  double fps() const override { return meta_.fps; }
  int64_t frame_count() const override { return meta_.frame_count; }
  std::string describe() const override { return "recording:" + dir_.string(); }
  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override;

  const std::filesystem::path& dir() const { return dir_; }
  const RecordingMeta& meta() const { return meta_; }
  // Goes back to frame 0 (training and tests read a recording more than once).
  void rewind() { next_ = 0; }

 private:
  void read_frame(const std::filesystem::path& file, cv::Mat& out);

  std::filesystem::path dir_;
  RecordingMeta meta_;
  std::vector<FrameInfo> stamps_;  // one per frame, from timestamps.csv
  int64_t next_ = 0;
  std::vector<unsigned char> bytes_;  // the file being decoded, reused from frame to frame
  cv::Mat decoded_;                   // decoder output, copied into the caller's buffer
};

// Writes a recording into a temporary folder beside `dir` and renames it into place on finish(), so a
// reader never sees half a recording and an existing folder is replaced only when the new one is whole.
class RecordingWriter {
 public:
  // Fails (InputError) if the folder that would hold `dir` does not exist, or if `dir` exists and
  // `overwrite` is false. With `overwrite`, an existing `dir` is replaced only if it is a recording
  // (has meta.yml) or an empty folder, so a mistyped --out cannot wipe an unrelated folder. Frames are
  // stored in `format`.
  RecordingWriter(std::filesystem::path dir, cv::Size size, double fps, std::string source,
                  bool overwrite = false, FrameFormat format = FrameFormat::kPng);
  ~RecordingWriter();  // without finish(): the temporary folder is removed
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Appends a pair (CV_8UC1 of the recording's size); info's frame id and timestamps go to
  // timestamps.csv. Frame files are numbered by the order of the calls, 0, 1, 2, ...
  void write(const cv::Mat& left, const cv::Mat& right, const FrameInfo& info);
  // The folder being written, for extra files (calib.yml, truth.csv, labels/) before finish().
  const std::filesystem::path& staging_dir() const;
  // Frames written so far.
  int64_t frame_count() const;
  // Writes meta.yml and timestamps.csv, then renames the folder into place.
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace headtrack::io
