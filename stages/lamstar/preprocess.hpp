// The LAMSTAR detector's pre-processing of one window (thesis 6.9, Figure 6.5, after Rowley's [1]), on
// the pixels inside the window's ellipse only:
//   1. the ellipse mask: the window's pixels inside the inscribed ellipse, gathered strip after strip
//      (layout.hpp) by the project's gather kernel;
//   2. the linear intensity correction: the plane a*x + b*y + c closest to the intensities (least
//      squares over the ellipse) is subtracted: a brightness gradient across the face (side light) is
//      removed. The ellipse is symmetric about its centre, so a = sum(x g) / sum(x^2) and
//      b = sum(y g) / sum(y^2) exactly; fixed point (Q16) and integer throughout, so every machine gives
//      the same bits;
//   3. histogram equalization of the corrected values (in half grey levels) over the ellipse: value v
//      becomes round(255 (cdf(v) - cdf_min) / (n - cdf_min)), which undoes camera gain and contrast;
//   4. the mapping to [-1, 1] (6.9): e -> (2e - 255) / 255, kept as the integers 2e - 255 (the scale
//      does not change a SOM winner or a cosine), with each strip's Euclidean length for the
//      normalization to unit length.
// A window with no contrast at all after the correction (every corrected value equal) gives zeros and
// lengths of 0: no module can match it.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "lamstar/layout.hpp"

namespace headtrack::lamstar {

class Preprocessor {
 public:
  explicit Preprocessor(const WindowLayout& layout, const kernels::Table& kernels = kernels::active());

  // Pre-processes the W x H window whose top-left pixel is `top_left` in `image` (CV_8UC1; the window
  // must lie inside). The result stays in query() and norms() until the next call.
  void process(const cv::Mat& image, cv::Point top_left);
  // The same from pixels already gathered in layout order (layout().pixels() bytes).
  void process_gathered(const uint8_t* pixels);

  const WindowLayout& layout() const { return *layout_; }
  // 2e - 255 per pixel, in [-255, 255], layout order.
  const int16_t* query() const { return query_.data(); }
  // Euclidean length of each strip of query().
  const std::vector<double>& norms() const { return norms_; }
  const uint8_t* gathered() const { return gathered_.data(); }

 private:
  const WindowLayout* layout_;
  const kernels::Table* kernels_;
  int64_t sum_x2_ = 0, sum_y2_ = 0;
  int32_t slope_limit_ = 0;
  std::vector<uint8_t> gathered_;
  std::vector<int16_t> corrected_;
  std::vector<uint32_t> histogram_, odd_;
  std::vector<int16_t> query_;
  std::vector<double> norms_;
};

}  // namespace headtrack::lamstar
