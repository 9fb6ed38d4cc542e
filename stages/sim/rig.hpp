// The simulated rig: two identical pinhole cameras, rectified by construction (no distortion, no
// rotation), the right camera `baseline` mm to the right of the left one. Pixel coordinates follow
// OpenCV: integer values are pixel centres, (0, 0) the centre of the top-left pixel.
#pragma once

#include <opencv2/core.hpp>

#include "calib/stereo_calibration.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

class Rig {
 public:
  explicit Rig(const RigConfig& config);

  cv::Size size() const { return size_; }
  double focal_px() const { return f_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  double baseline_mm() const { return baseline_; }
  double fps() const { return fps_; }
  // x position of camera `cam` (0 left, 1 right) in rig coordinates.
  double camera_x(int cam) const { return cam == 0 ? 0.0 : baseline_; }

  // Projection of a rig point (mm) into camera `cam`.
  cv::Point2d project(const cv::Vec3d& p, int cam) const {
    return {f_ * (p[0] - camera_x(cam)) / p[2] + cx_, f_ * p[1] / p[2] + cy_};
  }
  // Disparity left x - right x of a point at depth z: baseline * f / z.
  double disparity(double z_mm) const { return baseline_ * f_ / z_mm; }
  // Half width of one camera's view at depth z (mm), from the principal point to the image edge.
  double half_view_mm(double z_mm) const { return (size_.width / 2.0) * z_mm / f_; }
  bool inside(const cv::Point2d& q) const {
    return q.x >= -0.5 && q.y >= -0.5 && q.x < size_.width - 0.5 && q.y < size_.height - 0.5;
  }

  // K1 = K2, D = 0, R = I, T = (-baseline, 0, 0) mm: what calib.yml holds for this rig.
  calib::StereoCalibration calibration() const;

 private:
  cv::Size size_;
  double f_, cx_, cy_, baseline_, fps_;
};

}  // namespace headtrack::sim
