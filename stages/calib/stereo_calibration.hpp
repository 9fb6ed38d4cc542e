// A stereo calibration as stored in calib.yml (OpenCV FileStorage): K1 D1 K2 D2 R T and the image
// size; the rectification (R1 R2 P1 P2 Q and the remap tables) is derived from them, never stored.
// A calibration made from chessboards (stages/calib/chessboard.hpp) also carries its reprojection
// errors; they are written as extra fields and read back when present, never required.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace headtrack::calib {

// How well a chessboard calibration fits its views (pixels, root mean square of the reprojection
// error). Empty (rms_px < 0) for a calibration that was not fitted, e.g. the simulator's exact one.
struct CalibrationQuality {
  double rms_px = -1;       // cv::stereoCalibrate's RMS over both cameras and all views
  double left_rms_px = -1;  // each camera's own cv::calibrateCamera RMS
  double right_rms_px = -1;
  std::vector<std::string> view_names;  // one per view used, e.g. "01" for left01.png/right01.png
  cv::Mat per_view_errors;              // N x 2 CV_64F: left, right RMS per view
  std::vector<std::string> skipped;     // views left out, each with its reason
};

struct StereoCalibration {
  cv::Size image_size;
  cv::Mat K1, D1, K2, D2;  // 3x3 CV_64F intrinsics, 1xN distortion
  cv::Mat R, T;            // right camera from left: 3x3 rotation, 3x1 translation (units of the board: mm)
  CalibrationQuality quality;  // optional
};

// Throws io::InputError naming the file on a missing, unreadable or malformed calibration: a missing
// field, a matrix of the wrong shape or type, a non-finite value, R not a rotation, a bad image size.
StereoCalibration load_calibration(const std::filesystem::path& file);
// Written to a temporary file and renamed, so an existing file is replaced whole or left as it was.
// Throws io::InputError naming the file if it cannot be written, std::invalid_argument on a
// calibration that load_calibration would refuse.
void save_calibration(const StereoCalibration& calib, const std::filesystem::path& file);

struct Rectification {
  cv::Mat R1, R2, P1, P2, Q;           // cv::stereoRectify, alpha 0, zero disparity at infinity
  cv::Mat map1x, map1y, map2x, map2y;  // fixed-point remap tables (CV_16SC2 + CV_16UC1)
  double focal_px = 0;                 // P1(0,0)
  double baseline = 0;                 // |T| in calibration units
};

Rectification rectify(const StereoCalibration& calib);

}  // namespace headtrack::calib
