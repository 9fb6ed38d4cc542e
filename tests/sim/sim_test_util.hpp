// Small scene builders shared by the simulator tests.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "sim/scene.hpp"

namespace headtrack::sim::testing {

// A synthetic "face" image: a bright Gaussian blob centred on the face rectangle over a textured dark
// field, so the rendered blob's centroid is an independent measure of where the face centre went.
// flat >= 0: a flat field of that value instead of the texture.
inline std::filesystem::path write_blob_face(const std::filesystem::path& dir, cv::Rect& rect, uint64_t seed,
                                             int flat = -1) {
  cv::Mat img(120, 100, CV_8U);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 10, 40);
  if (flat >= 0) img.setTo(flat);
  rect = cv::Rect(20, 28, 60, 64);
  const double cx = rect.x + (rect.width - 1) / 2.0, cy = rect.y + (rect.height - 1) / 2.0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      const double v = 200.0 * std::exp(-r2 / (2 * 10.0 * 10.0));
      if (v > 1) img.at<uchar>(y, x) = cv::saturate_cast<uchar>(v + 20);
    }
  }
  const auto file = dir / "blob_face.png";
  cv::imwrite(file.string(), img);
  return file;
}

inline PersonConfig face_at(const std::filesystem::path& image, const cv::Rect& rect, const cv::Vec3d& at,
                            const std::string& name) {
  PersonConfig p;
  p.name = name;
  p.image = image;
  p.rect = rect;
  p.trajectory.kind = TrajectoryConfig::Kind::Static;
  p.trajectory.center = at;
  return p;
}

// Intensity-weighted centroid of pixels above `threshold` (after subtracting it).
inline cv::Point2d bright_centroid(const cv::Mat& img, double threshold) {
  double sx = 0, sy = 0, s = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double v = img.at<uchar>(y, x) - threshold;
      if (v > 0) {
        sx += v * x;
        sy += v * y;
        s += v;
      }
    }
  }
  return s > 0 ? cv::Point2d(sx / s, sy / s) : cv::Point2d(-1, -1);
}

}  // namespace headtrack::sim::testing
