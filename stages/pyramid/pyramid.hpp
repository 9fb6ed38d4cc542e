// Size reduction (thesis 5.2 (3)): the image is searched at its own size and at two reductions by
// 1.2 (the face window is the trained minimum face; a nearer, larger face fits it at a smaller
// level). Each level is the previous one reduced by the factor with cv::resize INTER_LINEAR (one
// thread, 320 x 240: 0.05 ms for both reductions, against 0.31 ms for INTER_AREA; NOTES.md).
//
// Level sizes are rounded: level k = round(level k-1 / factor), so 320 x 240 -> 267 x 200 -> 223 x 167,
// and the true scale of a level differs a little from 1.2^k, and between x and y. The coordinate
// maps use the exact per-axis ratios and cv::resize's pixel-centre convention
// (x_src = (x_dst + 0.5) * src_w / dst_w - 0.5), so a point maps back onto the same image content.
#pragma once

#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace headtrack::pyramid {

struct PyramidConfig {
  cv::Size base;        // level 0, the input image
  double factor = 1.2;  // each reduction divides the size by this (> 1)
  int reductions = 2;   // the thesis: two
};

class Pyramid {
 public:
  explicit Pyramid(const PyramidConfig& config);

  int levels() const { return static_cast<int>(sizes_.size()); }  // reductions + 1
  cv::Size size(int level) const { return sizes_.at(static_cast<size_t>(level)); }
  // Level-0 pixels per pixel of `level`, per axis (1.2^level, up to rounding).
  cv::Point2d scale(int level) const;

  // Fills reduced[k] with level k + 1 (reduced.size() == reductions). in: CV_8UC1 of the base size.
  // Each output is allocated only if it is not already of its level's size and type (the engine
  // passes headers of pooled buffers of the right size, which are written in place).
  void process(const cv::Mat& in, std::span<cv::Mat> reduced) const;

  // A point (sub-pixel, pixel centres at integers) of `level` in level-0 coordinates, and back.
  cv::Point2d to_base(const cv::Point2d& p, int level) const;
  cv::Point2d from_base(const cv::Point2d& p, int level) const;
  // A window of `level` as a level-0 rectangle (sub-pixel corners, rounded to the nearest pixel):
  // the same image content at the larger size.
  cv::Rect rect_to_base(const cv::Rect& r, int level) const;

 private:
  std::vector<cv::Size> sizes_;
};

}  // namespace headtrack::pyramid
