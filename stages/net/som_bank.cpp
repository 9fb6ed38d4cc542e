#include "net/som_bank.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace headtrack::net {

double confidence_percent(uint32_t sad, size_t pixels) {
  if (pixels == 0) return 100.0;
  return static_cast<double>(sad) / (static_cast<double>(pixels) * 255.0) * 100.0;
}

uint32_t sad_for_confidence(double percent, size_t pixels) {
  const double p = std::clamp(percent, 0.0, 100.0);
  // The small epsilon keeps a threshold given as the confidence of an exact SAD (as printed) from
  // rounding to the SAD below it.
  return static_cast<uint32_t>(std::floor(p / 100.0 * static_cast<double>(pixels) * 255.0 + 1e-6));
}

namespace {

size_t checked_length(int w, int h, const std::vector<kernels::Span>& spans) {
  if (w < 1 || h < 1) {
    throw std::invalid_argument("SOM bank: the face window must be at least 1x1, not " + std::to_string(w) +
                                "x" + std::to_string(h));
  }
  return kernels::span_pixels(spans);
}

}  // namespace

SomBank::SomBank(int w, int h, size_t reserve)
    : w_(w), h_(h), spans_(kernels::ellipse_spans(w, h)), len_(checked_length(w, h, spans_)) {
  data_.reserve(reserve * len_);
  sums_.reserve(reserve);
  block_sums_.reserve(reserve * blocks_);
}

SomBank::SomBank(int w, int h, std::vector<uint8_t> data) : SomBank(w, h) {
  if (data.size() % len_ != 0) {
    throw std::invalid_argument("SOM bank: " + std::to_string(data.size()) +
                                " bytes is not a whole number of vectors of " + std::to_string(len_));
  }
  data_ = std::move(data);
  const size_t n = data_.size() / len_;
  sums_.resize(n);
  block_sums_.resize(n * blocks_);
  for (size_t i = 0; i < n; ++i) {
    sums_[i] = kernels::byte_sum(vector(i), len_);
    update_blocks(i);
  }
}

void SomBank::update_blocks(size_t i) {
  kernels::active().block_sums(vector(i), len_, block_sums_.data() + i * blocks_);
}

void SomBank::push_back(const uint8_t* v) {
  data_.insert(data_.end(), v, v + len_);
  sums_.push_back(kernels::byte_sum(v, len_));
  block_sums_.resize(block_sums_.size() + blocks_);
  update_blocks(count() - 1);
}

void SomBank::set(size_t i, const uint8_t* v) {
  std::memcpy(data_.data() + i * len_, v, len_);
  sums_[i] = kernels::byte_sum(v, len_);
  update_blocks(i);
}

}  // namespace headtrack::net
