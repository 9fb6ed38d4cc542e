// The background test (thesis 5.2 (6)): a snapshot of the scene with nobody in view; a window the
// recognizer accepted is a face only if its pixels inside the ellipse are closer (by SAD) to the
// recognizer's winner than to the snapshot's window at the same place. Equal counts as background.
// One test per camera and pyramid level: the snapshot must have the size of the images it tests.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "scan/window_scorer.hpp"

namespace headtrack::scan {

class BackgroundTest {
 public:
  // snapshot: CV_8UC1 (copied). Throws std::invalid_argument for another type.
  BackgroundTest(const cv::Mat& snapshot, int w, int h, const kernels::Table& kernels = kernels::active());

  const cv::Mat& snapshot() const { return snapshot_; }

  // SAD between the ellipse pixels of `image` and of the snapshot at the window centred on `centre`
  // (a valid centre of both; the image must have the snapshot's size: std::invalid_argument otherwise).
  uint32_t background_sad(const cv::Mat& image, cv::Point centre);

  // recognizer_sad < background_sad(image, centre).
  bool is_face(const cv::Mat& image, cv::Point centre, uint32_t recognizer_sad) {
    return recognizer_sad < background_sad(image, centre);
  }

 private:
  cv::Mat snapshot_;
  WindowScorer scorer_;
  std::vector<uint8_t> a_;
  std::vector<uint8_t> b_;
};

}  // namespace headtrack::scan
