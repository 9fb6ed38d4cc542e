#include "smoothing/median_filter.hpp"

#include <algorithm>
#include <cassert>
#include <stdexcept>

namespace headtrack::smoothing {

namespace {

double median(std::array<double, MedianFilter::kMaxWindow>& v, int n) {
  std::sort(v.begin(), v.begin() + n);
  return n % 2 == 1 ? v[static_cast<size_t>(n / 2)]
                    : 0.5 * (v[static_cast<size_t>(n / 2 - 1)] + v[static_cast<size_t>(n / 2)]);
}

}  // namespace

MedianFilter::MedianFilter(int window) : window_(window) {
  if (window < 1 || window > kMaxWindow) throw std::invalid_argument("median filter: window must be 1 .. 16");
}

cv::Point3d MedianFilter::push(const cv::Point3d& p) {
  ring_[static_cast<size_t>(next_)] = p;
  next_ = (next_ + 1) % window_;
  count_ = std::min(count_ + 1, window_);
  return value();
}

cv::Point3d MedianFilter::value() const {
  assert(count_ > 0);
  std::array<double, kMaxWindow> xs{}, ys{}, zs{};
  for (int i = 0; i < count_; ++i) {
    const auto& q = ring_[static_cast<size_t>(i)];
    xs[static_cast<size_t>(i)] = q.x;
    ys[static_cast<size_t>(i)] = q.y;
    zs[static_cast<size_t>(i)] = q.z;
  }
  return {median(xs, count_), median(ys, count_), median(zs, count_)};
}

}  // namespace headtrack::smoothing
