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
  zeros_.assign(len_, 0);
}

kernels::Winner WindowScorer::winner_below(const uint8_t* query, const net::SomBank& bank,
                                           uint32_t bound) const {
  const kernels::BankView v = bank.view();
  // No bound: the kernel's own search (four vectors at a time) is the faster one.
  if (bound == UINT32_MAX) return kernels_->bank_winner(query, v);
  // Chunks of the partial-distance test: long enough that the SAD kernel runs at speed, short enough
  // that a hopeless vector is dropped after a few hundred bytes.
  constexpr size_t kChunk = 384;
  const uint32_t qsum = kernels_->sad(query, zeros_.data(), len_);
  kernels::Winner best{UINT32_MAX, bound};
  // While nothing is under the bound, every dropped vector leaves a lower bound on its SAD (its sum
  // difference or partial SAD, both at or over `bound`): their minimum bounds the winner's SAD.
  uint32_t floor = UINT32_MAX;
  for (size_t i = 0; i < v.count; ++i) {
    const uint32_t s = v.sums[i];
    const uint32_t diff = s > qsum ? s - qsum : qsum - s;  // |sum difference| <= SAD
    if (diff >= best.sad) {
      floor = std::min(floor, diff);
      continue;
    }
    const uint8_t* vec = v.data + i * v.stride;
    uint32_t sad = 0;
    for (size_t off = 0; off < len_ && sad < best.sad; off += kChunk) {
      sad += kernels_->sad(query + off, vec + off, std::min(kChunk, len_ - off));
    }
    if (sad < best.sad) {
      best = {static_cast<uint32_t>(i), sad};
    } else {
      floor = std::min(floor, sad);
    }
  }
  if (best.index == UINT32_MAX) best.sad = floor;
  return best;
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
