// Rectification (thesis 4.3): one camera's image remapped so that both cameras' images share rows
// (the epipolar lines), by a precomputed fixed-point remap table (cv::initUndistortRectifyMap with
// CV_16SC2 + CV_16UC1: integer source positions and a 1/32 px interpolation index) and cv::remap
// with bilinear interpolation (one thread, 320 x 240: 0.13 ms; NOTES.md). Pixels whose source is
// outside the raw image come out black.
#pragma once

#include <opencv2/core.hpp>

#include "calib/stereo_calibration.hpp"

namespace headtrack::rectify {

class Rectifier {
 public:
  // map_xy: CV_16SC2, map_frac: CV_16UC1, of one size (the image size), as cv::initUndistortRectifyMap
  // makes them for m1type CV_16SC2. The maps are shared, not copied (cv::Mat reference counting).
  Rectifier(const cv::Mat& map_xy, const cv::Mat& map_frac);

  // From one camera's intrinsics K, distortion D, rectifying rotation R and new projection P
  // (cv::stereoRectify's R1/P1 or R2/P2).
  static Rectifier from_camera(const cv::Mat& K, const cv::Mat& D, const cv::Mat& R, const cv::Mat& P,
                               cv::Size size);
  // The left or right camera of a calibration's rectification (calib::rectify()).
  static Rectifier left(const calib::Rectification& r) { return Rectifier(r.map1x, r.map1y); }
  static Rectifier right(const calib::Rectification& r) { return Rectifier(r.map2x, r.map2y); }

  cv::Size size() const { return map_xy_.size(); }

  // raw: CV_8UC1 of size(). out: allocated only if not already CV_8UC1 of size() (the engine passes a
  // header of a pooled buffer, written in place). `out` must not share memory with `raw`.
  void process(const cv::Mat& raw, cv::Mat& out) const;

  // Window-only (issue 19): the pixels `r` of the rectified image, the same values as process() gives
  // there (cv::remap computes each pixel from its own map entry); raw need hold only source_area(r).
  // out: the whole image (allocated if not).
  void process_area(const cv::Mat& raw, cv::Mat& out, const cv::Rect& r) const;
  // The raw pixels that the rectified pixels `r` are interpolated from (r clipped to the image first).
  cv::Rect source_area(const cv::Rect& r) const;

 private:
  cv::Mat map_xy_;
  cv::Mat map_frac_;
};

}  // namespace headtrack::rectify
