// Triangulation through the rectified projection (thesis 5.2 (11)): the disparity-to-depth matrix Q
// of cv::stereoRectify maps (x_left, y, d, 1) to homogeneous 3D in the rectified left camera's frame
// (units of the calibration's baseline, mm for the rig). For an ideal rectified pair with focal f,
// principal point (cx, cy) in both images and baseline b: X = (x - cx) b / d, Y = (y - cy) b / d,
// Z = b f / d, with d = x_left - x_right (stereo_matcher.hpp).
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "stereo/stereo_matcher.hpp"

namespace headtrack::stereo {

// The Q of an ideal rectified rig (what cv::stereoRectify gives for it, CALIB_ZERO_DISPARITY): the
// right camera `baseline` to the right of the left one, both with focal f and principal point
// (cx, cy). 4x4 CV_64F.
cv::Mat ideal_q(double focal_px, double cx, double cy, double baseline);

class Triangulator {
 public:
  // q: 4x4 (CV_32F or CV_64F), from cv::stereoRectify or ideal_q().
  explicit Triangulator(const cv::Mat& q);

  // The 3D point of the left image's pixel (x_left, y) at disparity d; nullopt when the point is at
  // or beyond infinity (the homogeneous w is not positive, e.g. d <= 0 on an ideal rig).
  std::optional<cv::Point3d> triangulate(double x_left, double y, double disparity) const;

  // Depth only (the same Q), nullopt as above.
  std::optional<double> depth(double disparity) const;

  // The disparity at which a point at depth z would appear (the inverse of depth(): for predicting a
  // search range from a 3D position), nullopt for z <= 0 or a Q without a depth term.
  std::optional<double> disparity_at_depth(double z) const;

  // The 3D position of a matched window's centre (the face centre), whichever image was tracked:
  // the centre in the left image is (Match::x_left + (w - 1) / 2, y + (h - 1) / 2). nullopt for a
  // rejected match or a point at infinity.
  std::optional<cv::Point3d> triangulate(const Match& match, const cv::Rect& window) const;

  const cv::Matx44d& q() const { return q_; }

 private:
  cv::Matx44d q_;
};

}  // namespace headtrack::stereo
