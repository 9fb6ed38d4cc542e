// The calibration side of shading correction (thesis 4.2.3): BLACK and WHITE per camera, each the
// average of up to 512 frames after a 3x3 median of each frame (the median removes salt-and-pepper
// impulse noise), and the folder that stores them:
//   left_black.png left_white.png right_black.png right_white.png   8-bit grayscale PNG (lossless)
//   shading.yml   what it is, when it was made, from which recordings, how many frames, the median used,
//                 the image size and the output constant of the correction
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>

#include "headtrack/kernels/kernels.hpp"
#include "io/frame_source.hpp"
#include "shading/shading_correction.hpp"

namespace headtrack::shading {

// How each frame is filtered before averaging.
struct MedianOptions {
  // 0 (the thesis): every pixel becomes the median of its 3x3 neighbourhood. T > 0: a pixel becomes the
  // median only where it differs from it by more than T grey levels, so impulses go but the per-pixel
  // gain and offset (the fixed pattern the correction is meant to remove) stay. < 0: no median.
  int threshold = 0;
};

// The running average of one camera's calibration frames.
class FrameAverager {
 public:
  FrameAverager(cv::Size size, MedianOptions median);
  // frame: CV_8UC1 of size(); throws std::invalid_argument otherwise.
  void add(const cv::Mat& frame);
  int count() const { return count_; }
  cv::Size size() const { return sum_.size(); }
  // The mean of the filtered frames, rounded to 8 bits (CV_8UC1). Requires count() > 0.
  cv::Mat average() const;

 private:
  cv::Mat sum_;       // CV_32SC1: 512 frames of 255 fit many times over
  cv::Mat filtered_;  // scratch
  MedianOptions median_;
  int count_ = 0;
};

// Filters one frame as FrameAverager does (into out, CV_8UC1).
void median_filter(const cv::Mat& frame, const MedianOptions& median, cv::Mat& out);

struct ShadingInfo {
  std::string created;       // UTC, ISO 8601
  std::string black_source;  // FrameSource::describe() of each recording
  std::string white_source;
  int black_frames = 0;
  int white_frames = 0;
  MedianOptions median;
  double constant = 230.0;  // the corrected white level (ShadingCorrection's constant)
};

enum class Camera { kLeft, kRight };

struct ShadingCalibration {
  cv::Size size;
  cv::Mat left_black, left_white, right_black, right_white;  // CV_8UC1 of size
  ShadingInfo info;

  const cv::Mat& black(Camera c) const { return c == Camera::kLeft ? left_black : right_black; }
  const cv::Mat& white(Camera c) const { return c == Camera::kLeft ? left_white : right_white; }
  // The per-pixel correction of one camera, applied with the SIMD kernel of `kernels`.
  ShadingCorrection correction(Camera c, const kernels::Table& kernels = kernels::active()) const;
};

struct CalibrateOptions {
  int max_frames = 512;  // frames averaged per recording (fewer if the recording is shorter)
  MedianOptions median;
  double constant = 230.0;
};

// Called after each frame pair: which recording ("black" or "white"), frames done, frames to do.
using Progress = std::function<void(const char* which, int done, int total)>;

// Averages both recordings, per camera. Throws io::InputError naming the recording if one is empty, the
// two differ in size, or WHITE is not brighter than BLACK over most of the image (swapped, or the lens
// not uncovered).
ShadingCalibration calibrate(io::FrameSource& black, io::FrameSource& white, const CalibrateOptions& options,
                             const Progress& progress = {});

// Writes the folder through a temporary folder renamed into place. An existing `dir` is replaced only if
// `overwrite` (otherwise std::runtime_error naming it, and nothing is written).
void save_shading(const ShadingCalibration& calib, const std::filesystem::path& dir, bool overwrite = false);

// Reads a folder written by save_shading. Throws io::InputError naming the file on a missing or
// unreadable image, an image that is not 8-bit grayscale or not of the recorded size, or a bad shading.yml.
ShadingCalibration load_shading(const std::filesystem::path& dir);

}  // namespace headtrack::shading
