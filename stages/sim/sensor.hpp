// The sensor model of one camera, applied to the rendered radiance (float, 0..255):
//   out = round(offset(x,y) + exposure * vignette(x,y) * gain(x,y) * radiance + noise), clamped to 0..255
// offset and gain are fixed patterns drawn once from the seed; noise is drawn per frame from the seed and
// the frame number, so any frame can be rendered alone and comes out the same.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "sim/scene.hpp"

namespace headtrack::sim {

class Sensor {
 public:
  Sensor(const SensorConfig& config, cv::Size size, int camera, uint64_t seed);

  // radiance: CV_32FC1 of size(); out: CV_8UC1 (reallocated only if needed).
  void apply(const cv::Mat& radiance, int64_t frame, cv::Mat& out) const;

  cv::Size size() const { return gain_.size(); }
  const cv::Mat& gain() const { return gain_; }      // CV_32F: exposure * vignette * per-pixel gain
  const cv::Mat& offset() const { return offset_; }  // CV_32F, DN
  double noise_sigma() const { return noise_sigma_; }

 private:
  cv::Mat gain_, offset_;
  double noise_sigma_;
  int camera_;
  uint64_t seed_;
};

// A well-mixed 64-bit hash (splitmix64), for deriving independent seeds.
uint64_t mix_seed(uint64_t a, uint64_t b);

}  // namespace headtrack::sim
