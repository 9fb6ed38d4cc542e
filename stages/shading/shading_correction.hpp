// Shading correction (thesis 4.2.3): out = constant * (in - BLACK) / (WHITE - BLACK) per pixel, applied to
// the whole image once per frame with the fixed-point kernel (kernels.hpp, ShadeRowFn).
#pragma once

#include <opencv2/core.hpp>

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::shading {

class ShadingCorrection {
 public:
  // black and white: CV_8UC1 of one size (the calibration averages). `constant` sets the output level
  // of the white field (the thesis raises it when corrected images come out dark). Pixels where
  // white <= black carry no signal and come out black.
  ShadingCorrection(const cv::Mat& black, const cv::Mat& white, double constant = 230.0,
                    const kernels::Table& kernels = kernels::active());

  cv::Size size() const { return black_.size(); }
  const cv::Mat& black() const { return black_; }
  const cv::Mat& gain() const { return gain_; }  // CV_16UC1, Q8.8

  // in: CV_8UC1 of size(). out is (re)allocated only if it has another size or type.
  void apply(const cv::Mat& in, cv::Mat& out) const;
  // Only the pixels `r` (window-only front end, issue 19): the values apply() gives there. out: the
  // whole image (allocated if not).
  void apply_area(const cv::Mat& in, cv::Mat& out, const cv::Rect& r) const;

 private:
  cv::Mat black_;
  cv::Mat gain_;
  const kernels::Table* kernels_;
};

}  // namespace headtrack::shading
