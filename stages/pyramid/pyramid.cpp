#include "pyramid/pyramid.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace headtrack::pyramid {

Pyramid::Pyramid(const PyramidConfig& config) {
  if (config.base.width < 1 || config.base.height < 1)
    throw std::invalid_argument("pyramid: empty base size");
  if (!(config.factor > 1.0)) throw std::invalid_argument("pyramid: the reduction factor must be above 1");
  if (config.reductions < 0) throw std::invalid_argument("pyramid: negative number of reductions");
  sizes_.push_back(config.base);
  for (int k = 0; k < config.reductions; ++k) {
    const cv::Size prev = sizes_.back();
    const cv::Size next(static_cast<int>(std::lround(prev.width / config.factor)),
                        static_cast<int>(std::lround(prev.height / config.factor)));
    if (next.width < 1 || next.height < 1) throw std::invalid_argument("pyramid: a level would be empty");
    sizes_.push_back(next);
    x_taps_.push_back(taps(prev.width, next.width));
    y_taps_.push_back(taps(prev.height, next.height));
  }
}

Pyramid::Taps Pyramid::taps(int src, int dst) {
  // cv::resize's INTER_LINEAR tables (imgproc/resize.cpp, resizeGeneric_ with fixed-point weights).
  Taps t;
  t.first.resize(static_cast<size_t>(dst));
  t.w0.resize(static_cast<size_t>(dst));
  t.w1.resize(static_cast<size_t>(dst));
  t.clamp_from = dst;
  const double scale = static_cast<double>(src) / dst;
  for (int d = 0; d < dst; ++d) {
    auto f = static_cast<float>((d + 0.5) * scale - 0.5);
    int s = cvFloor(f);
    f -= static_cast<float>(s);
    if (s < 0) {
      f = 0;
      s = 0;
    }
    if (s + 1 >= src) {
      t.clamp_from = std::min(t.clamp_from, d);
      if (s >= src - 1) {
        f = 0;
        s = src - 1;
      }
    }
    const auto i = static_cast<size_t>(d);
    t.first[i] = s;
    t.w0[i] = cv::saturate_cast<int16_t>((1.f - f) * 2048);
    t.w1[i] = cv::saturate_cast<int16_t>(f * 2048);
  }
  return t;
}

cv::Rect Pyramid::source_area(const cv::Rect& r, int level) const {
  if (level < 1 || level >= levels()) throw std::invalid_argument("pyramid: source_area of level 0 or none");
  const cv::Rect c = r & cv::Rect(cv::Point(0, 0), size(level));
  if (c.empty()) return {};
  const Taps& tx = x_taps_[static_cast<size_t>(level - 1)];
  const Taps& ty = y_taps_[static_cast<size_t>(level - 1)];
  const cv::Size src = size(level - 1);
  const int x0 = tx.first[static_cast<size_t>(c.x)];
  const int x1 = std::min(src.width - 1, tx.first[static_cast<size_t>(c.x + c.width - 1)] + 1);
  const int y0 = ty.first[static_cast<size_t>(c.y)];
  const int y1 = std::min(src.height - 1, ty.first[static_cast<size_t>(c.y + c.height - 1)] + 1);
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

void Pyramid::reduce_area(const cv::Mat& src, cv::Mat& dst, int level, const cv::Rect& r) const {
  if (level < 1 || level >= levels()) throw std::invalid_argument("pyramid: reduce_area of level 0 or none");
  if (src.type() != CV_8UC1 || src.size() != size(level - 1))
    throw std::invalid_argument("pyramid: reduce_area's source is not the level below");
  dst.create(size(level), CV_8UC1);
  const cv::Rect c = r & cv::Rect(cv::Point(0, 0), size(level));
  if (c.empty()) return;
  const Taps& tx = x_taps_[static_cast<size_t>(level - 1)];
  const Taps& ty = y_taps_[static_cast<size_t>(level - 1)];
  const int last_row = src.rows - 1;
  // The horizontal pass of one source row over the area's columns (32-bit sums, as cv::resize's). Per
  // thread: one front end serves several frames at once on the graph.
  thread_local std::vector<int> row0, row1;
  row0.resize(static_cast<size_t>(c.width));
  row1.resize(static_cast<size_t>(c.width));
  const auto horizontal = [&](int y, std::vector<int>& out) {
    const uint8_t* s = src.ptr(y);
    for (int i = 0; i < c.width; ++i) {
      const int dx = c.x + i;
      const auto d = static_cast<size_t>(dx);
      const int sx = tx.first[d];
      out[static_cast<size_t>(i)] =
          dx < tx.clamp_from ? s[sx] * tx.w0[d] + s[sx + 1] * tx.w1[d] : s[sx] * 2048;
    }
  };
  int have0 = -1, have1 = -1;  // the source rows in row0 and row1
  for (int dy = c.y; dy < c.y + c.height; ++dy) {
    const auto yi = static_cast<size_t>(dy);
    const int y0 = ty.first[yi], y1 = std::min(y0 + 1, last_row);
    if (have0 != y0) {
      if (have1 == y0) {
        std::swap(row0, row1);
        have0 = y0;
        have1 = -1;
      } else {
        horizontal(y0, row0);
        have0 = y0;
      }
    }
    if (have1 != y1) {
      horizontal(y1, row1);
      have1 = y1;
    }
    const int b0 = ty.w0[yi], b1 = ty.w1[yi];
    uint8_t* o = dst.ptr(dy) + c.x;
    const int* s0 = row0.data();
    const int* s1 = row1.data();
    for (int i = 0; i < c.width; ++i) {
      const int v = ((((s0[i] >> 4) * b0) >> 16) + (((s1[i] >> 4) * b1) >> 16) + 2) >> 2;
      o[i] = static_cast<uint8_t>(std::clamp(v, 0, 255));
    }
  }
}

cv::Point2d Pyramid::scale(int level) const {
  const cv::Size s = size(level);
  return {static_cast<double>(sizes_[0].width) / s.width, static_cast<double>(sizes_[0].height) / s.height};
}

void Pyramid::process(const cv::Mat& in, std::span<cv::Mat> reduced) const {
  if (in.type() != CV_8UC1 || in.size() != sizes_[0]) {
    throw std::invalid_argument("pyramid: input is not an 8-bit image of the configured size");
  }
  if (reduced.size() + 1 != sizes_.size())
    throw std::invalid_argument("pyramid: wrong number of output levels");
  const cv::Mat* src = &in;
  for (size_t k = 0; k < reduced.size(); ++k) {
    reduced[k].create(sizes_[k + 1], CV_8UC1);  // no-op for a buffer of the right size
    cv::resize(*src, reduced[k], sizes_[k + 1], 0, 0, cv::INTER_LINEAR);
    src = &reduced[k];
  }
}

cv::Point2d Pyramid::to_base(const cv::Point2d& p, int level) const {
  cv::Point2d q = p;
  for (int k = level; k > 0; --k) {  // level k -> k - 1
    const cv::Size dst = size(k), src = size(k - 1);
    q.x = (q.x + 0.5) * src.width / dst.width - 0.5;
    q.y = (q.y + 0.5) * src.height / dst.height - 0.5;
  }
  return q;
}

cv::Point2d Pyramid::from_base(const cv::Point2d& p, int level) const {
  cv::Point2d q = p;
  for (int k = 1; k <= level; ++k) {  // level k - 1 -> k
    const cv::Size dst = size(k), src = size(k - 1);
    q.x = (q.x + 0.5) * dst.width / src.width - 0.5;
    q.y = (q.y + 0.5) * dst.height / src.height - 0.5;
  }
  return q;
}

cv::Rect Pyramid::rect_to_base(const cv::Rect& r, int level) const {
  // The rectangle's outer edges (pixel boundaries at -0.5 and w - 0.5 around the pixel centres).
  const cv::Point2d tl = to_base(cv::Point2d(r.x - 0.5, r.y - 0.5), level);
  const cv::Point2d br = to_base(cv::Point2d(r.x + r.width - 0.5, r.y + r.height - 0.5), level);
  const int x0 = static_cast<int>(std::lround(tl.x + 0.5)), y0 = static_cast<int>(std::lround(tl.y + 0.5));
  const int x1 = static_cast<int>(std::lround(br.x + 0.5)), y1 = static_cast<int>(std::lround(br.y + 0.5));
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace headtrack::pyramid
