// video:LEFT,RIGHT and sbs:FILE, read with OpenCV's FFmpeg backend.
#include <fmt/format.h>

#include <cmath>
#include <opencv2/videoio.hpp>
#include <string>
#include <utility>

#include "io/image_file.hpp"
#include "io/sources.hpp"

namespace headtrack::io::detail {

namespace fs = std::filesystem;

namespace {

// One opened video file with what its container says about it.
struct Video {
  fs::path path;
  cv::VideoCapture capture;
  cv::Size size;
  double fps = 0;
  int64_t frame_count = -1;  // -1: the container does not say
  cv::Mat frame;             // the decoded (BGR) frame, reused

  explicit Video(fs::path p) : path(std::move(p)) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw InputError(path.string() + ": no such video file");
    if (!fs::is_regular_file(path, ec)) throw InputError(path.string() + ": not a file");
    try {
      capture.open(path.string(), cv::CAP_FFMPEG);
    } catch (const cv::Exception& e) {
      throw InputError(path.string() + ": cannot open as a video: " + e.msg);
    }
    if (!capture.isOpened())
      throw InputError(path.string() + ": cannot open as a video (unknown format or corrupt)");
    size = cv::Size(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)),
                    static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)));
    if (size.width <= 0 || size.height <= 0)
      throw InputError(path.string() + ": the video has no frame size");
    fps = capture.get(cv::CAP_PROP_FPS);
    const double n = capture.get(cv::CAP_PROP_FRAME_COUNT);
    if (n > 0 && std::isfinite(n)) frame_count = std::llround(n);
  }

  // The next frame into `frame`; false at the end. A frame of another size than the first is an error.
  bool next(int64_t index) {
    bool ok = false;
    try {
      ok = capture.read(frame);
    } catch (const cv::Exception& e) {
      throw InputError(path.string() + ": cannot decode frame " + std::to_string(index) + ": " + e.msg);
    }
    if (!ok || frame.empty()) return false;
    if (frame.size() != size) {
      throw InputError(path.string() + ": frame " + std::to_string(index) + " is " + size_text(frame.size()) +
                       ", the video's first frames are " + size_text(size));
    }
    return true;
  }
};

double choose_fps(const Video& video, double override_fps) {
  if (override_fps > 0) return override_fps;
  if (video.fps > 0 && std::isfinite(video.fps)) return video.fps;
  throw InputError(video.path.string() + ": the video does not say its frame rate");
}

int64_t timestamp_ns(int64_t index, double fps) {
  return std::llround(static_cast<double>(index) * 1e9 / fps);
}

class VideoPairSource final : public FrameSource {
 public:
  VideoPairSource(const fs::path& left, const fs::path& right, double fps)
      : left_(left), right_(right), fps_(choose_fps(left_, fps)) {
    if (left_.size != right_.size) {
      throw InputError("video sizes differ: " + left.string() + " is " + size_text(left_.size) + ", " +
                       right.string() + " is " + size_text(right_.size));
    }
    // Pairs are taken by index, so two rates mean the videos do not run together; an explicit rate
    // says the caller knows better.
    if (fps <= 0 && right_.fps > 0 && std::abs(left_.fps - right_.fps) > 1e-3 * left_.fps) {
      throw InputError("video frame rates differ: " + left.string() + " runs at " +
                       std::to_string(left_.fps) + " fps, " + right.string() + " at " +
                       std::to_string(right_.fps) +
                       " (pairs are taken by index; give a frame rate to accept that)");
    }
    if (left_.frame_count >= 0 && right_.frame_count >= 0) {
      frame_count_ = std::min(left_.frame_count, right_.frame_count);
    }
  }

  cv::Size size() const override { return left_.size; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return frame_count_; }
  std::string describe() const override {
    return "video:" + left_.path.string() + "," + right_.path.string();
  }

  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override {
    if (!left_.next(index_) || !right_.next(index_)) return false;
    to_gray(left_.path, left_.frame, left);
    to_gray(right_.path, right_.frame, right);
    info.frame_id = index_;
    info.left_timestamp_ns = info.right_timestamp_ns = timestamp_ns(index_, fps_);
    ++index_;
    return true;
  }

 private:
  Video left_, right_;
  double fps_;
  int64_t frame_count_ = -1;
  int64_t index_ = 0;
};

class SideBySideSource final : public FrameSource {
 public:
  SideBySideSource(const fs::path& file, double fps) : video_(file), fps_(choose_fps(video_, fps)) {
    if (video_.size.width % 2 != 0) {
      throw InputError(file.string() + ": width " + std::to_string(video_.size.width) +
                       " is odd, cannot split it into left | right halves");
    }
    half_ = cv::Size(video_.size.width / 2, video_.size.height);
  }

  cv::Size size() const override { return half_; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return video_.frame_count; }
  std::string describe() const override { return "sbs:" + video_.path.string(); }

  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override {
    if (!video_.next(index_)) return false;
    // Each half is converted straight into the caller's buffer.
    to_gray(video_.path, video_.frame(cv::Rect(0, 0, half_.width, half_.height)), left);
    to_gray(video_.path, video_.frame(cv::Rect(half_.width, 0, half_.width, half_.height)), right);
    info.frame_id = index_;
    info.left_timestamp_ns = info.right_timestamp_ns = timestamp_ns(index_, fps_);
    ++index_;
    return true;
  }

 private:
  Video video_;
  double fps_;
  cv::Size half_;
  int64_t index_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_video_pair(const fs::path& left, const fs::path& right, double fps) {
  return std::make_unique<VideoPairSource>(left, right, fps);
}

std::unique_ptr<FrameSource> open_side_by_side(const fs::path& file, double fps) {
  return std::make_unique<SideBySideSource>(file, fps);
}

}  // namespace headtrack::io::detail
