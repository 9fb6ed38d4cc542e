#include "sim/sensor.hpp"

#include <cmath>

namespace headtrack::sim {

uint64_t mix_seed(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9e3779b97f4a7c15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Sensor::Sensor(const SensorConfig& config, cv::Size size, int camera, uint64_t seed)
    : noise_sigma_(config.effective(camera).noise_sigma), camera_(camera), seed_(seed) {
  const SensorConfig::Effective c = config.effective(camera);
  gain_.create(size, CV_32F);
  // Vignetting: v(r) = 1 / (1 + k r^2)^2 (the cos^4 law's shape), k set so the corners lose `vignetting`.
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  const double r2_corner = cx * cx + cy * cy;
  const double k = c.vignetting > 0 ? (1.0 / std::sqrt(1.0 - c.vignetting) - 1.0) / r2_corner : 0.0;
  const double exposure = c.exposure;
  for (int y = 0; y < size.height; ++y) {
    float* g = gain_.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      const double q = 1.0 + k * r2;
      g[x] = static_cast<float>(exposure / (q * q));
    }
  }
  offset_ = cv::Mat(size, CV_32F, cv::Scalar(c.offset));
  cv::RNG rng(mix_seed(seed, 0x5e7504ULL + static_cast<uint64_t>(camera)));
  if (c.gain_sigma > 0) {
    cv::Mat pattern(size, CV_32F);
    rng.fill(pattern, cv::RNG::NORMAL, 1.0, c.gain_sigma);
    cv::max(pattern, 0.0, pattern);
    gain_ = gain_.mul(pattern);
  }
  if (c.offset_sigma > 0) {
    cv::Mat pattern(size, CV_32F);
    rng.fill(pattern, cv::RNG::NORMAL, 0.0, c.offset_sigma);
    offset_ += pattern;
    cv::max(offset_, 0.0, offset_);
  }
}

void Sensor::apply(const cv::Mat& radiance, int64_t frame, cv::Mat& out) const {
  CV_Assert(radiance.type() == CV_32FC1 && radiance.size() == gain_.size());
  cv::Mat v = radiance.mul(gain_);
  v += offset_;
  if (noise_sigma_ > 0) {
    cv::Mat noise(v.size(), CV_32F);
    cv::RNG rng(
        mix_seed(mix_seed(seed_, static_cast<uint64_t>(frame)), 0xa015eULL + static_cast<uint64_t>(camera_)));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma_);
    v += noise;
  }
  v.convertTo(out, CV_8U);  // rounds and saturates
}

}  // namespace headtrack::sim
