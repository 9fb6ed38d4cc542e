#include "sim/rig.hpp"

#include <cmath>
#include <numbers>

namespace headtrack::sim {

Rig::Rig(const RigConfig& c)
    : size_(c.size),
      // The image spans hfov from the left edge of pixel 0 to the right edge of pixel w-1.
      f_((c.size.width / 2.0) / std::tan(c.hfov_deg * std::numbers::pi / 360.0)),
      cx_((c.size.width - 1) / 2.0),
      cy_((c.size.height - 1) / 2.0),
      baseline_(c.baseline_mm),
      fps_(c.fps) {}

calib::StereoCalibration Rig::calibration() const {
  calib::StereoCalibration c;
  c.image_size = size_;
  c.K1 = (cv::Mat_<double>(3, 3) << f_, 0, cx_, 0, f_, cy_, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -baseline_, 0, 0);
  return c;
}

}  // namespace headtrack::sim
