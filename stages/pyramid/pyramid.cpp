#include "pyramid/pyramid.hpp"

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
