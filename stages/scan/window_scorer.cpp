#include "scan/window_scorer.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace headtrack::scan {

WindowScorer::WindowScorer(int w, int h, const kernels::Table& kernels)
    : w_(w),
      h_(h),
      spans_(kernels::ellipse_spans(w, h)),
      len_(kernels::span_pixels(spans_)),
      kernels_(&kernels) {
  if (w < 1 || h < 1) {
    throw std::invalid_argument("window scorer: the face window must be at least 1x1, not " +
                                std::to_string(w) + "x" + std::to_string(h));
  }
  window_.resize(len_);
}

kernels::Winner WindowScorer::winner_below(const uint8_t* query, const net::SomBank& bank,
                                           uint32_t bound) const {
  return kernels_->bank_winner(query, view(bank), bound);
}

cv::Rect WindowScorer::centres(cv::Size size) const {
  if (size.width < w_ || size.height < h_) return {};
  return {w_ / 2, h_ / 2, size.width - w_ + 1, size.height - h_ + 1};
}

void WindowScorer::gather(const cv::Mat& image, cv::Point centre, uint8_t* out) const {
  const uint8_t* window = image.ptr(centre.y - h_ / 2) + (centre.x - w_ / 2);
  kernels_->gather(window, static_cast<ptrdiff_t>(image.step[0]), spans_.data(), spans_.size(), out);
}

void WindowScorer::check(const cv::Mat& image, const net::SomBank& bank, const char* who) const {
  if (image.type() != CV_8UC1)
    throw std::invalid_argument(std::string(who) + ": the image must be 8-bit grayscale");
  if (bank.width() != w_ || bank.height() != h_) {
    throw std::invalid_argument(std::string(who) + ": the bank holds " + std::to_string(bank.width()) + "x" +
                                std::to_string(bank.height()) + " faces, the scan looks for " +
                                std::to_string(w_) + "x" + std::to_string(h_));
  }
}

}  // namespace headtrack::scan
