#include "train/elliptical_head_tracker.hpp"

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
}

void EllipticalHeadTracker::set_frame(const cv::Mat& frame) {
  if (frame.type() != CV_8UC1)
    throw std::invalid_argument("elliptical head tracker: frame is not 8-bit gray");
  cv::Sobel(frame, gx_, CV_16S, 1, 0, 3);
  cv::Sobel(frame, gy_, CV_16S, 0, 1, 3);
}

double EllipticalHeadTracker::score(cv::Point centre) const {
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
  cv::Point best = centre;
  double best_score = -1;
  int best_dist = 0;
  for (int y = centre.y - ry; y <= centre.y + ry; ++y) {
    for (int x = centre.x - rx; x <= centre.x + rx; ++x) {
      const double s = score({x, y});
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
