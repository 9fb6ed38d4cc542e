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

#include <cstdint>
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

  // Window-only reduction (the tracker's predicted window, issue 19): the pixels `r` of `level` (>= 1)
  // from `src`, the whole level - 1 image of which only source_area(r, level) need be computed. The
  // same values as process() gives there, bit for bit: cv::resize's INTER_LINEAR for 8-bit images
  // (OpenCV 4.6: 11-bit coefficients, the horizontal sums in 32 bits, the vertical blend as its SIMD
  // path does it, ((S0 >> 4) * b0 >> 16) + ((S1 >> 4) * b1 >> 16) rounded by 2 bits), computed per
  // output pixel from per-column and per-row tables, so any part of a level is what the whole gives.
  // tests/pyramid checks it against cv::resize. dst: the whole level image (allocated if not).
  void reduce_area(const cv::Mat& src, cv::Mat& dst, int level, const cv::Rect& r) const;
  // The level - 1 pixels that reduce_area(., ., level, r) reads (r clipped to the level first).
  cv::Rect source_area(const cv::Rect& r, int level) const;

 private:
  struct Taps {  // one axis of one reduction: the first source pixel and the two weights (Q11)
    std::vector<int> first;
    std::vector<int16_t> w0, w1;
    int clamp_from = 0;  // outputs from here on take their one source pixel (the right or bottom edge)
  };
  static Taps taps(int src, int dst);

  std::vector<cv::Size> sizes_;
  std::vector<Taps> x_taps_, y_taps_;  // per reduction (level k from k - 1 at index k - 1)
};

}  // namespace headtrack::pyramid
