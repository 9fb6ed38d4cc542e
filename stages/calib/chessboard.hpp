// Stereo calibration from chessboard pairs: find the pairs in a folder, the board's inner corners in
// each image (with sub-pixel refinement), calibrate each camera and then the pair (OpenCV calib3d).
// A pair where the board is not found in both images is skipped and reported, never fatal by itself.
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/stereo_calibration.hpp"

namespace headtrack::calib {

struct Board {
  cv::Size inner_corners;  // columns x rows of inner corners, e.g. 9x6
  double square = 1;       // side of one square, in the unit T will have (mm)
};

// The board's corners in its own plane (z = 0), row by row, in the order cv::findChessboardCorners gives.
std::vector<cv::Point3f> board_points(const Board& board);

// Finds the board's inner corners in an 8-bit grayscale image and refines them to sub-pixel accuracy.
// Returns false if the whole board is not found.
bool find_corners(const cv::Mat& gray, cv::Size inner_corners, std::vector<cv::Point2f>& corners);

// Reads an image as 8-bit grayscale; throws io::InputError naming the file if it is missing or unreadable.
cv::Mat read_gray(const std::filesystem::path& file);

struct ImagePair {
  std::string name;  // what tells the pair apart: "01" for left01.png / right01.png
  std::filesystem::path left, right;
};

// The pairs in `dir`, sorted by name: files leftNAME.EXT with rightNAME.EXT (an image extension,
// case-insensitive, e.g. left01.png and right01.png, left_3.jpg and right_3.jpg), or the same file names
// in the subfolders left/ and right/. Throws io::InputError naming the folder or the file if the folder is
// missing, holds no pairs, or holds a left image without its right one (or the other way round).
std::vector<ImagePair> find_image_pairs(const std::filesystem::path& dir);

struct StereoView {
  std::string name;
  std::vector<cv::Point2f> left, right;  // the board's corners in each image
};

struct StereoViews {
  cv::Size image_size;
  std::vector<StereoView> views;
  std::vector<std::string> skipped;  // "NAME: board not found in left04.png", one per pair left out
};

// Called after each pair with how many are done, the total, and the pair's name.
using Progress = std::function<void(size_t done, size_t total, const std::string& name)>;

// Reads every pair and finds the board in both images. Throws io::InputError naming the file on an
// unreadable image, a left and right of different sizes, or pairs of different sizes.
StereoViews detect_views(const std::vector<ImagePair>& pairs, cv::Size inner_corners,
                         const Progress& progress = {});

// One camera's calibration from point correspondences (cv::calibrateCamera).
struct CameraFit {
  cv::Mat K, D;
  double rms_px = 0;
  std::vector<double> per_view_px;
  std::vector<cv::Mat> rvecs, tvecs;
};
// `flags` are cv::CALIB_* flags (e.g. cv::CALIB_FIX_K3 for the four-coefficient model of Bouguet's toolbox).
CameraFit calibrate_camera(const std::vector<std::vector<cv::Point3f>>& object_points,
                           const std::vector<std::vector<cv::Point2f>>& image_points, cv::Size image_size,
                           int flags = 0);

// Calibrates each camera, then the pair (cv::stereoCalibrate refining both together), and records the
// RMS and per-view errors in the result's quality (with `views.skipped`). Throws io::InputError if fewer
// than `min_views` views remain (the message lists the skipped ones).
StereoCalibration calibrate_stereo(const StereoViews& views, const Board& board, size_t min_views = 5);

// 3D positions of matched image points in the rectified left camera's frame (board units): undistorts
// and rectifies each side's points and triangulates them with P1 and P2.
std::vector<cv::Point3d> triangulate(const StereoCalibration& calib, const Rectification& rect,
                                     const std::vector<cv::Point2f>& left,
                                     const std::vector<cv::Point2f>& right);

// How well a calibration reproduces one view's board: the distances of adjacent triangulated corners
// against the square, and the row difference of each corner between the rectified images.
struct BoardCheck {
  int distances = 0;       // adjacent corner pairs measured
  double mean_square = 0;  // their mean distance (board units)
  double mean_error = 0;   // (mean_square - square) / square
  double worst_error = 0;  // largest |distance - square| / square
  double row_diff_px = 0;  // mean |y_left - y_right| after rectification
  double depth = 0;        // mean z of the corners in the rectified left camera (board units)
};
BoardCheck check_view(const StereoCalibration& calib, const Rectification& rect, const StereoView& view,
                      const Board& board);

}  // namespace headtrack::calib
