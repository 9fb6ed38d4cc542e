// A stereo calibration as stored in calib.yml (OpenCV FileStorage): K1 D1 K2 D2 R T and the image
// size; the rectification (R1 R2 P1 P2 Q and the remap tables) is derived from them, never stored.
// A calibration made from chessboards (stages/calib/chessboard.hpp) also carries its reprojection
// errors; they are written as extra fields and read back when present, never required.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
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
// `image_size` (the frames' size) stands in for a missing image_size field. A file with OpenCV's names
// (M1 for K1) is refused with the hint to pass it as intrinsics.yml,extrinsics.yml.
StereoCalibration load_calibration(const std::filesystem::path& file,
                                   std::optional<cv::Size> image_size = std::nullopt);

// OpenCV's own stereo calibration files, as its samples/cpp/stereo_calib.cpp writes them and
// stereo_match.cpp reads them: intrinsics.yml (M1 D1 M2 D2) and extrinsics.yml (R T, and the
// rectification R1 R2 P1 P2 Q, which headtrack derives itself and does not read). They hold no image
// size: `image_size` gives it (the recording's, or --image-size); an image_size field in intrinsics.yml
// (which save_opencv_calibration writes and OpenCV's readers ignore) is used when present and must
// agree. Errors as load_calibration's, naming the file.
StereoCalibration load_opencv_calibration(const std::filesystem::path& intrinsics,
                                          const std::filesystem::path& extrinsics,
                                          std::optional<cv::Size> image_size = std::nullopt);
// Writes both files (each to a temporary name, then renamed) so that OpenCV's stereo_match can read a
// headtrack calibration: M1 D1 M2 D2 and image_size; R T and this rectification's R1 R2 P1 P2 Q.
void save_opencv_calibration(const StereoCalibration& calib, const std::filesystem::path& intrinsics,
                             const std::filesystem::path& extrinsics);

// A --calib value: "FILE" (headtrack's calib.yml) or "INTRINSICS,EXTRINSICS" (OpenCV's pair, see
// load_opencv_calibration). `image_size`: the frames' size, for files that have none.
StereoCalibration load_calibration_spec(const std::string& spec,
                                        std::optional<cv::Size> image_size = std::nullopt);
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
