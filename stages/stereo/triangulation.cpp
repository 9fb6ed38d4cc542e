#include "stereo/triangulation.hpp"

#include <cmath>
#include <stdexcept>

namespace headtrack::stereo {

cv::Mat ideal_q(double focal_px, double cx, double cy, double baseline) {
  if (!(focal_px > 0) || !(baseline > 0))
    throw std::invalid_argument("ideal_q: focal and baseline must be positive");
  // cv::stereoRectify's Q with Tx = -baseline (the right camera at +baseline, T = R2 t = (-b, 0, 0))
  // and equal principal points: w = -d / Tx = d / b.
  cv::Mat q = cv::Mat::zeros(4, 4, CV_64F);
  q.at<double>(0, 0) = 1;
  q.at<double>(0, 3) = -cx;
  q.at<double>(1, 1) = 1;
  q.at<double>(1, 3) = -cy;
  q.at<double>(2, 3) = focal_px;
  q.at<double>(3, 2) = 1.0 / baseline;
  return q;
}

Triangulator::Triangulator(const cv::Mat& q) {
  if (q.rows != 4 || q.cols != 4 || q.channels() != 1 || (q.depth() != CV_32F && q.depth() != CV_64F)) {
    throw std::invalid_argument("triangulation: Q must be a 4x4 floating-point matrix");
  }
  cv::Mat qd;
  q.convertTo(qd, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) q_(r, c) = qd.at<double>(r, c);
}

std::optional<cv::Point3d> Triangulator::triangulate(double x_left, double y, double disparity) const {
  const cv::Vec4d p = q_ * cv::Vec4d(x_left, y, disparity, 1.0);
  if (!(p[3] > 0) || !std::isfinite(p[3])) return std::nullopt;
  return cv::Point3d(p[0] / p[3], p[1] / p[3], p[2] / p[3]);
}

std::optional<cv::Point3d> Triangulator::triangulate(const Match& match, const cv::Rect& window) const {
  if (!match.ok()) return std::nullopt;
  return triangulate(match.x_left + (window.width - 1) / 2.0, window.y + (window.height - 1) / 2.0,
                     match.disparity);
}

std::optional<double> Triangulator::depth(double disparity) const {
  // Z / W of Q (x, y, d, 1): the depth row and the w row do not depend on x and y for a rectified Q.
  const double z = q_(2, 2) * disparity + q_(2, 3);
  const double w = q_(3, 2) * disparity + q_(3, 3);
  if (!(w > 0)) return std::nullopt;
  return z / w;
}

std::optional<double> Triangulator::disparity_at_depth(double z) const {
  // z = (q22 d + q23) / (q32 d + q33)  =>  d = (q23 - z q33) / (z q32 - q22).
  const double den = z * q_(3, 2) - q_(2, 2);
  if (!(z > 0) || den == 0) return std::nullopt;
  return (q_(2, 3) - z * q_(3, 3)) / den;
}

}  // namespace headtrack::stereo
