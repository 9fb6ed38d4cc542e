// A frame source over frames held in memory: for replay benchmarks (no file decoding measured) and
// for tests. Frames are preloaded once; read() hands out headers over them (no copy, no allocation),
// so a reader must not write into the images it gets.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/frame_source.hpp"

namespace headtrack::engine::flow {

class MemorySource : public io::FrameSource {
 public:
  // Reads up to max_frames frames of `source` (all of them with -1) into memory; `repeat` plays them
  // that many times in a row, frame ids and timestamps going on counting (a longer replay of the same
  // frames). Throws io::InputError when the source has no frame, std::invalid_argument on repeat < 1.
  MemorySource(io::FrameSource& source, int64_t max_frames = -1, int repeat = 1);

  cv::Size size() const override { return size_; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return static_cast<int64_t>(left_.size()) * repeat_; }
  std::string describe() const override { return "memory:" + from_; }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override;

  // Back to the first frame.
  void rewind() { next_ = 0; }
  int64_t loaded() const { return static_cast<int64_t>(left_.size()); }

 private:
  std::vector<cv::Mat> left_, right_;
  std::vector<io::FrameInfo> info_;
  cv::Size size_;
  double fps_ = 0;
  std::string from_;
  int repeat_ = 1;
  int64_t next_ = 0;
  int64_t period_ns_ = 0;  // the span of one pass, added to the timestamps of each repetition
};

}  // namespace headtrack::engine::flow
