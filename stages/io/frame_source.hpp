// Stereo frame sources: a recording folder, two video files, one side-by-side video, an image sequence
// (and live cameras, stages/capture). Every source gives 8-bit grayscale left and right frames of one
// size with one frame id and their timestamps, written into buffers the caller hands in.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>

namespace headtrack::io {

// Bad or unreadable input. The message names the file and what is wrong.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FrameInfo {
  int64_t frame_id = 0;           // 0, 1, 2, ... in the source's order
  int64_t left_timestamp_ns = 0;  // camera (or recording) timestamps
  int64_t right_timestamp_ns = 0;
  // Live sources: when the pair reached this host (its later half's first packet), on the steady clock
  // (std::chrono::steady_clock, CLOCK_MONOTONIC); 0 where there is no such moment (files).
  int64_t arrival_steady_ns = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  // The size of each of the left and right frames.
  virtual cv::Size size() const = 0;
  virtual double fps() const = 0;
  // Number of frames, or -1 where it is not known in advance (live cameras).
  virtual int64_t frame_count() const = 0;
  // A short description for meta.yml and logs: "recording:/path", "video:a.mp4,b.mp4", ...
  virtual std::string describe() const = 0;

  // Reads the next pair into left and right (CV_8UC1 of size()). If they already have that type and
  // size their buffers are written in place (the engine passes pooled buffers), otherwise they are
  // (re)allocated. Returns false at the end of the source. Throws InputError on a bad frame.
  virtual bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) = 0;
};

// Opens a source from its command-line spelling:
//   DIR or recording:DIR      a recording folder (meta.yml inside); timestamps from timestamps.csv
//   video:LEFT,RIGHT          two video files, frame i of each is pair i
//   sbs:FILE                  one video, left half | right half (its width must be even)
//   images:LEFT,RIGHT         two folders of images (sorted by name), or two printf-style patterns
//                             (left_%04d.png, numbered from 0 or 1 until the first missing file)
// Frames of videos and images are converted to 8-bit gray; left and right must have one size. Their
// timestamps are frame_index / fps, from the video's frame rate (images: SourceOptions::fps, default
// kDefaultImageFps). A video's frame_count() is what its container says and may be off by a few
// frames; read() returns false when either side runs out.
// An unknown prefix: UnknownSourceKind; a missing or unreadable file, sizes that differ: InputError
// naming it. Live cameras are not opened here: stages/input opens every input, files and cameras.
constexpr double kDefaultImageFps = 30.0;

// The file inputs above, for messages and --help.
inline constexpr const char* kFileSourceSpellings =
    "a recording folder, recording:DIR, video:LEFT,RIGHT, sbs:FILE, images:LEFT,RIGHT";

// A spelling whose prefix names no kind of file source (a camera input, or a typo).
class UnknownSourceKind : public InputError {
 public:
  using InputError::InputError;
};

struct SourceOptions {
  // > 0: videos and images: this frame rate (and the timestamps from it) instead of their own.
  // Recordings keep theirs (timestamps.csv).
  double fps = 0;
};

std::unique_ptr<FrameSource> open_source(const std::string& spec);
std::unique_ptr<FrameSource> open_source(const std::string& spec, const SourceOptions& options);

}  // namespace headtrack::io
