#include "shading/shading_correction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace headtrack::shading {

ShadingCorrection::ShadingCorrection(const cv::Mat& black, const cv::Mat& white, double constant,
                                     const kernels::Table& kernels)
    : kernels_(&kernels) {
  if (black.type() != CV_8UC1 || white.type() != CV_8UC1) {
    throw std::invalid_argument("shading correction: BLACK and WHITE must be 8-bit grayscale images");
  }
  if (black.size() != white.size()) {
    throw std::invalid_argument("shading correction: BLACK and WHITE differ in size");
  }
  if (!(constant > 0 && constant <= 255)) {
    throw std::invalid_argument("shading correction: the constant must be in (0, 255]");
  }
  black_ = black.clone();
  gain_.create(black.size(), CV_16UC1);
  for (int y = 0; y < black.rows; ++y) {
    const uint8_t* b = black.ptr(y);
    const uint8_t* w = white.ptr(y);
    auto* g = gain_.ptr<uint16_t>(y);
    for (int x = 0; x < black.cols; ++x) {
      const int range = int{w[x]} - int{b[x]};
      g[x] = range <= 0 ? 0 : static_cast<uint16_t>(std::min(65535.0, std::round(256.0 * constant / range)));
    }
  }
}

void ShadingCorrection::apply(const cv::Mat& in, cv::Mat& out) const {
  if (in.type() != CV_8UC1 || in.size() != black_.size()) {
    throw std::invalid_argument("shading correction: input is not an 8-bit image of the calibration's size");
  }
  out.create(in.size(), CV_8UC1);
  const auto shade = kernels_->shade_row;
  const auto n = static_cast<size_t>(in.cols);
  for (int y = 0; y < in.rows; ++y) shade(in.ptr(y), black_.ptr(y), gain_.ptr<uint16_t>(y), out.ptr(y), n);
}

void ShadingCorrection::apply_area(const cv::Mat& in, cv::Mat& out, const cv::Rect& r) const {
  if (in.type() != CV_8UC1 || in.size() != black_.size()) {
    throw std::invalid_argument("shading correction: input is not an 8-bit image of the calibration's size");
  }
  out.create(in.size(), CV_8UC1);
  const cv::Rect c = r & cv::Rect(cv::Point(0, 0), in.size());
  if (c.empty()) return;
  const auto shade = kernels_->shade_row;
  const auto n = static_cast<size_t>(c.width);
  for (int y = c.y; y < c.y + c.height; ++y)
    shade(in.ptr(y) + c.x, black_.ptr(y) + c.x, gain_.ptr<uint16_t>(y) + c.x, out.ptr(y) + c.x, n);
}

}  // namespace headtrack::shading
