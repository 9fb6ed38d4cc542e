#include "scan/background_test.hpp"

#include <stdexcept>

namespace headtrack::scan {

BackgroundTest::BackgroundTest(const cv::Mat& snapshot, int w, int h, const kernels::Table& kernels)
    : scorer_(w, h, kernels), a_(scorer_.length()), b_(scorer_.length()) {
  if (snapshot.type() != CV_8UC1) {
    throw std::invalid_argument("background test: the snapshot must be an 8-bit grayscale image");
  }
  snapshot_ = snapshot.clone();
}

uint32_t BackgroundTest::background_sad(const cv::Mat& image, cv::Point centre) {
  if (image.type() != CV_8UC1 || image.size() != snapshot_.size()) {
    throw std::invalid_argument("background test: the image is not an 8-bit image of the snapshot's size");
  }
  if (!scorer_.valid(image.size(), centre)) {
    throw std::invalid_argument("background test: the window at the given centre leaves the image");
  }
  scorer_.gather(image, centre, a_.data());
  scorer_.gather(snapshot_, centre, b_.data());
  return scorer_.kernels().sad(a_.data(), b_.data(), a_.size());
}

}  // namespace headtrack::scan
