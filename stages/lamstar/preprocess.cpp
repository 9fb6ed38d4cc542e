#include "lamstar/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace headtrack::lamstar {

Preprocessor::Preprocessor(const WindowLayout& layout, const kernels::Table& kernels)
    : layout_(&layout),
      kernels_(&kernels),
      gathered_(layout.pixels()),
      corrected_(layout.pixels()),
      query_(layout.pixels()),
      norms_(layout.strips()) {
  int32_t most = 1;
  for (size_t i = 0; i < layout.pixels(); ++i) {
    sum_x2_ += int64_t{layout.x2()[i]} * layout.x2()[i];
    sum_y2_ += int64_t{layout.y2()[i]} * layout.y2()[i];
    most = std::max({most, std::abs(int32_t{layout.x2()[i]}), std::abs(int32_t{layout.y2()[i]})});
  }
  slope_limit_ = (int32_t{1} << 28) / most;
}

void Preprocessor::process(const cv::Mat& image, cv::Point top_left) {
  if (image.type() != CV_8UC1) throw std::invalid_argument("LAMSTAR: the image must be 8-bit grayscale");
  if (!cv::Rect(0, 0, image.cols, image.rows).contains(top_left) ||
      top_left.x + layout_->width() > image.cols || top_left.y + layout_->height() > image.rows)
    throw std::invalid_argument("LAMSTAR: the window does not lie inside the image");
  const auto& spans = layout_->spans();
  kernels_->gather(image.ptr<uint8_t>(top_left.y, top_left.x), static_cast<ptrdiff_t>(image.step[0]),
                   spans.data(), spans.size(), gathered_.data());
  process_gathered(gathered_.data());
}

void Preprocessor::process_gathered(const uint8_t* g) {
  const size_t n = layout_->pixels();
  const int16_t* xs = layout_->x2().data();
  const int16_t* ys = layout_->y2().data();
  if (g != gathered_.data()) std::copy(g, g + n, gathered_.begin());
  // 2. The plane: with doubled coordinates X, Y, the fit is g ~ (A X + B Y) / 2^16 + c. The sums fit in
  // 32 bits (windows of at most 128 x 128: |X| <= 127, g <= 255, n <= 12868), so the loops vectorize.
  int32_t sxg = 0, syg = 0;
  for (size_t i = 0; i < n; ++i) {
    sxg += int32_t{xs[i]} * g[i];
    syg += int32_t{ys[i]} * g[i];
  }
  const auto q16 = [](int64_t num, int64_t den) {
    // round(num * 2^16 / den), den > 0
    const int64_t scaled = num * 65536;
    return static_cast<int32_t>(scaled >= 0 ? (scaled + den / 2) / den : -((-scaled + den / 2) / den));
  };
  // Slopes are clamped so that 2 (|a X| + |b Y|) < 2^30 (only a contrived window gets near it).
  const int32_t a = std::clamp(q16(sxg, sum_x2_), -slope_limit_, slope_limit_);
  const int32_t b = std::clamp(q16(syg, sum_y2_), -slope_limit_, slope_limit_);
  // Corrected value in half grey levels: round(2 (g - plane)), plane = (a X + b Y) / 2^16. A least-squares
  // plane of values in [0, 255] stays within a few hundred grey levels over the ellipse, so every term
  // is far inside 32 bits.
  // |plane| < 2^30 / 2^17 = 8192 grey levels after the clamp, so the corrected values fit in 16 bits
  // (|2 (g - plane)| < 16894), and 16-bit minima and maxima are SSE2 instructions.
  int16_t* corrected = corrected_.data();
  for (size_t i = 0; i < n; ++i)
    corrected[i] = static_cast<int16_t>(((int32_t{g[i]} << 17) - 2 * (a * xs[i] + b * ys[i]) + 32768) >> 16);
  int16_t lo16 = INT16_MAX, hi16 = INT16_MIN;
  for (size_t i = 0; i < n; ++i) {
    lo16 = std::min(lo16, corrected[i]);
    hi16 = std::max(hi16, corrected[i]);
  }
  const int32_t lo = lo16, hi = hi16;
  // 3. Histogram equalization over [lo, hi].
  if (n == 0 || lo == hi) {
    std::fill(query_.begin(), query_.end(), int16_t{0});
    std::fill(norms_.begin(), norms_.end(), 0.0);
    return;
  }
  // Two histograms, of the even and the odd pixels: neighbouring pixels often fall in one bin, and one
  // histogram's increments would wait on each other.
  const auto bins = static_cast<size_t>(hi - lo) + 1;
  histogram_.assign(bins, 0);
  odd_.assign(bins, 0);
  size_t i = 0;
  for (; i + 1 < n; i += 2) {
    ++histogram_[static_cast<size_t>(corrected[i] - lo)];
    ++odd_[static_cast<size_t>(corrected[i + 1] - lo)];
  }
  if (i < n) ++histogram_[static_cast<size_t>(corrected[i] - lo)];
  // cdf in place; the lowest value's count is cdf_min.
  uint32_t run = 0;
  for (size_t k = 0; k < bins; ++k) {
    run += histogram_[k] + odd_[k];
    histogram_[k] = run;
  }
  const uint32_t cdf_min = histogram_[0];
  // 4. e = round(255 (cdf - cdf_min) / (n - cdf_min)) in [0, 255] -> 2e - 255, per bin first (a window has
  // fewer bins than pixels); n - cdf_min > 0 since lo != hi.
  // round(255 x / span) as (x * ceil(255 * 2^32 / span) + 2^31) >> 32: no division or call per bin.
  const uint64_t span = n - cdf_min;
  const uint64_t k = ((uint64_t{255} << 32) + span - 1) / span;
  for (uint32_t& h : histogram_)
    h = 2 * static_cast<uint32_t>((uint64_t{h - cdf_min} * k + (uint64_t{1} << 31)) >> 32);
  int16_t* q = query_.data();
  for (i = 0; i < n; ++i)
    q[i] =
        static_cast<int16_t>(static_cast<int32_t>(histogram_[static_cast<size_t>(corrected[i] - lo)]) - 255);
  for (size_t s = 0; s < layout_->strips(); ++s) {
    int32_t sq = 0;  // 255^2 * 16384 < 2^31
    const size_t off = layout_->strip_offset(s), len = layout_->strip_length(s);
    for (size_t t = off; t < off + len; ++t) sq += int32_t{q[t]} * q[t];
    norms_[s] = std::sqrt(static_cast<double>(sq));
  }
}

}  // namespace headtrack::lamstar
