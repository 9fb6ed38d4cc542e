#include "engine/flow/memory_source.hpp"

#include <stdexcept>

namespace headtrack::engine::flow {

MemorySource::MemorySource(io::FrameSource& source, int64_t max_frames, int repeat)
    : size_(source.size()), fps_(source.fps()), from_(source.describe()), repeat_(repeat) {
  if (repeat < 1) throw std::invalid_argument("MemorySource: repeat must be at least 1");
  cv::Mat l, r;
  io::FrameInfo info;
  while ((max_frames < 0 || static_cast<int64_t>(left_.size()) < max_frames) && source.read(l, r, info)) {
    left_.push_back(l.clone());
    right_.push_back(r.clone());
    info_.push_back(info);
  }
  if (left_.empty()) throw io::InputError(from_ + ": no frame to load into memory");
  const int64_t step = info_.size() > 1 ? (info_.back().left_timestamp_ns - info_.front().left_timestamp_ns) /
                                              static_cast<int64_t>(info_.size() - 1)
                                        : 0;
  period_ns_ = info_.back().left_timestamp_ns - info_.front().left_timestamp_ns + step;
}

bool MemorySource::read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) {
  const int64_t n = loaded();
  if (next_ >= n * repeat_) return false;
  const int64_t pass = next_ / n, i = next_ % n;
  left = left_[static_cast<std::size_t>(i)];
  right = right_[static_cast<std::size_t>(i)];
  info = info_[static_cast<std::size_t>(i)];
  info.frame_id = next_;
  info.left_timestamp_ns += pass * period_ns_;
  info.right_timestamp_ns += pass * period_ns_;
  ++next_;
  return true;
}

}  // namespace headtrack::engine::flow
