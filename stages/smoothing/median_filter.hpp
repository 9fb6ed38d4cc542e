// Smoothing of the 3D output (thesis 5.2 (12)): the median of the last four 3D positions, taken per
// coordinate (the thesis compares 1D filters: Gaussian, averaging, median; four samples were its best
// compromise between jitter and latency). The median of an even count is the mean of the two middle
// values; until four positions have arrived it is the median of those there are (one: itself; two:
// their mean; three: the middle one), so the first output is never delayed.
#pragma once

#include <array>
#include <opencv2/core.hpp>

namespace headtrack::smoothing {

class MedianFilter {
 public:
  static constexpr int kMaxWindow = 16;

  // window: how many of the last positions are used (the thesis: 4), 1 .. kMaxWindow.
  explicit MedianFilter(int window = 4);

  // Adds a position and returns the median of the last min(count, window) positions.
  cv::Point3d push(const cv::Point3d& p);
  // The current median; requires count() > 0.
  cv::Point3d value() const;

  int window() const { return window_; }
  int count() const { return count_; }
  // Forgets every position (a lost track: the next lock starts afresh).
  void reset() { count_ = next_ = 0; }

 private:
  std::array<cv::Point3d, kMaxWindow> ring_{};
  int window_;
  int next_ = 0;
  int count_ = 0;
};

}  // namespace headtrack::smoothing
