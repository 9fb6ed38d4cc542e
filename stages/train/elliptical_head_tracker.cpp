#include "train/elliptical_head_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace headtrack::train {

EllipticalHeadTracker::EllipticalHeadTracker(int w, int h, int samples) {
  if (w < 4 || h < 4 || samples < 8) throw std::invalid_argument("elliptical head tracker: face too small");
  const double a = w / 2.0, b = h / 2.0;
  samples_.reserve(static_cast<size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    const double t = 2 * CV_PI * i / samples;
    const double px = a * std::cos(t), py = b * std::sin(t);
    // The normal of x^2/a^2 + y^2/b^2 = 1 is the gradient (x / a^2, y / b^2).
    double nx = px / (a * a), ny = py / (b * b);
    const double norm = std::hypot(nx, ny);
    nx /= norm;
    ny /= norm;
    samples_.push_back({cv::Point(static_cast<int>(std::lround(px)), static_cast<int>(std::lround(py))),
                        static_cast<float>(nx), static_cast<float>(ny)});
  }
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  for (const Sample& s : samples_) {
    x0 = std::min(x0, s.offset.x);
    y0 = std::min(y0, s.offset.y);
    x1 = std::max(x1, s.offset.x);
    y1 = std::max(y1, s.offset.y);
  }
  reach_ = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

void EllipticalHeadTracker::set_frame(const cv::Mat& frame) {
  if (frame.type() != CV_8UC1)
    throw std::invalid_argument("elliptical head tracker: frame is not 8-bit gray");
  frame.copyTo(frame_);
  gx_.create(frame.size(), CV_16S);
  gy_.create(frame.size(), CV_16S);
  computed_ = cv::Rect();
}

void EllipticalHeadTracker::cover(const cv::Rect& centres) const {
  const cv::Rect image(cv::Point(0, 0), frame_.size());
  const cv::Rect needed = cv::Rect(centres.x + reach_.x, centres.y + reach_.y,
                                   centres.width + reach_.width - 1, centres.height + reach_.height - 1) &
                          image;
  if (needed.empty() || (needed & computed_) == needed) return;
  // The union keeps what was computed valid. Sobel of a region of frame_ reads the pixels around it
  // from frame_ itself (the border is reflected only at the image's edges), so the values are those of
  // the whole frame's Sobel.
  const cv::Rect region = computed_.empty() ? needed : (needed | computed_);
  cv::Mat gx = gx_(region), gy = gy_(region);
  cv::Sobel(frame_(region), gx, CV_16S, 1, 0, 3);
  cv::Sobel(frame_(region), gy, CV_16S, 0, 1, 3);
  computed_ = region;
}

double EllipticalHeadTracker::score(cv::Point centre) const {
  cover(cv::Rect(centre, cv::Size(1, 1)));
  return score_covered(centre);
}

double EllipticalHeadTracker::score_covered(cv::Point centre) const {
  double sum = 0;
  for (const Sample& s : samples_) {
    const int x = centre.x + s.offset.x, y = centre.y + s.offset.y;
    if (x < 0 || y < 0 || x >= gx_.cols || y >= gx_.rows) continue;
    const float g = s.nx * gx_.at<int16_t>(y, x) + s.ny * gy_.at<int16_t>(y, x);
    sum += std::fabs(g);
  }
  return sum / static_cast<double>(samples_.size());
}

cv::Point EllipticalHeadTracker::search(cv::Point centre, int rx, int ry) const {
  if (rx >= 0 && ry >= 0) cover(cv::Rect(centre.x - rx, centre.y - ry, 2 * rx + 1, 2 * ry + 1));
  cv::Point best = centre;
  double best_score = -1;
  int best_dist = 0;
  for (int y = centre.y - ry; y <= centre.y + ry; ++y) {
    for (int x = centre.x - rx; x <= centre.x + rx; ++x) {
      const double s = score_covered({x, y});
      const int dist = std::abs(x - centre.x) + std::abs(y - centre.y);
      if (s > best_score || (s == best_score && dist < best_dist)) {
        best_score = s;
        best = {x, y};
        best_dist = dist;
      }
    }
  }
  return best;
}

}  // namespace headtrack::train
