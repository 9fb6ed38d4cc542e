#include "sim/blob_face.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace headtrack::sim {

std::filesystem::path write_blob_face(const std::filesystem::path& dir) {
  cv::Mat img(120, 100, CV_8U);
  cv::RNG rng(7);
  rng.fill(img, cv::RNG::UNIFORM, 10, 40);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double r2 = (x - 49.5) * (x - 49.5) + (y - 59.5) * (y - 59.5);
      const double v =
          200.0 * std::exp(-r2 / (2 * 12.0 * 12.0)) + 15.0 * std::sin(x * 0.7) * std::cos(y * 0.5);
      if (v > 1) img.at<uchar>(y, x) = cv::saturate_cast<uchar>(v + 20);
    }
  }
  const std::filesystem::path file = dir / "blob_face.png";
  cv::imwrite(file.string(), img);
  return file;
}

}  // namespace headtrack::sim
