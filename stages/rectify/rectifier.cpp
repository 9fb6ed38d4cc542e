#include "rectify/rectifier.hpp"

#include <algorithm>
#include <climits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace headtrack::rectify {

Rectifier::Rectifier(const cv::Mat& map_xy, const cv::Mat& map_frac) : map_xy_(map_xy), map_frac_(map_frac) {
  if (map_xy.type() != CV_16SC2 || map_frac.type() != CV_16UC1) {
    throw std::invalid_argument("rectifier: the maps must be CV_16SC2 and CV_16UC1 (fixed point)");
  }
  if (map_xy.size() != map_frac.size() || map_xy.empty()) {
    throw std::invalid_argument("rectifier: the two maps are empty or differ in size");
  }
}

Rectifier Rectifier::from_camera(const cv::Mat& K, const cv::Mat& D, const cv::Mat& R, const cv::Mat& P,
                                 cv::Size size) {
  cv::Mat xy, frac;
  cv::initUndistortRectifyMap(K, D, R, P, size, CV_16SC2, xy, frac);
  return Rectifier(xy, frac);
}

void Rectifier::process(const cv::Mat& raw, cv::Mat& out) const {
  if (raw.type() != CV_8UC1 || raw.size() != size()) {
    throw std::invalid_argument("rectifier: input is not an 8-bit image of the calibration's size");
  }
  out.create(size(), CV_8UC1);  // no-op for a buffer of the right size
  if (out.data == raw.data) throw std::invalid_argument("rectifier: output and input share memory");
  cv::remap(raw, out, map_xy_, map_frac_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
}

void Rectifier::process_area(const cv::Mat& raw, cv::Mat& out, const cv::Rect& r) const {
  if (raw.type() != CV_8UC1 || raw.size() != size()) {
    throw std::invalid_argument("rectifier: input is not an 8-bit image of the calibration's size");
  }
  out.create(size(), CV_8UC1);
  if (out.data == raw.data) throw std::invalid_argument("rectifier: output and input share memory");
  const cv::Rect c = r & cv::Rect(cv::Point(0, 0), size());
  if (c.empty()) return;
  cv::Mat dst = out(c);
  cv::remap(raw, dst, map_xy_(c), map_frac_(c), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
}

cv::Rect Rectifier::source_area(const cv::Rect& r) const {
  const cv::Rect c = r & cv::Rect(cv::Point(0, 0), size());
  if (c.empty()) return {};
  int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
  for (int y = c.y; y < c.y + c.height; ++y) {
    const auto* xy = map_xy_.ptr<cv::Vec2s>(y);
    for (int x = c.x; x < c.x + c.width; ++x) {
      x0 = std::min<int>(x0, xy[x][0]);
      x1 = std::max<int>(x1, xy[x][0]);
      y0 = std::min<int>(y0, xy[x][1]);
      y1 = std::max<int>(y1, xy[x][1]);
    }
  }
  // Bilinear: the integer source position and the next pixel in x and y.
  return cv::Rect(cv::Point(x0, y0), cv::Point(x1 + 2, y1 + 2)) & cv::Rect(cv::Point(0, 0), size());
}

}  // namespace headtrack::rectify
