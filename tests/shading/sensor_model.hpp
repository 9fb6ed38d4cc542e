// A camera sensor with shading, as thesis 4.2.3 models it: c = gain * I * a + offset, plus noise.
// I is vignetting (a cos^4-like fall-off) times a slow illumination gradient; gain and offset vary
// smoothly over the sensor and per pixel (fixed pattern); each frame adds Gaussian noise and
// salt-and-pepper impulses. Seeded, so a failure can be repeated.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>

namespace headtrack::test {

struct SensorParams {
  cv::Size size{320, 240};
  double corner_vignetting = 0.55;  // I at the corners relative to the centre
  double prnu = 0.01;               // per-pixel gain, standard deviation (relative)
  double dsnu = 1.0;                // per-pixel offset, standard deviation (grey levels)
  double offset = 12.0;             // mean offset (grey levels)
  double noise = 1.0;               // temporal noise per frame, standard deviation (grey levels)
  double impulses = 0.001;          // fraction of pixels hit by salt or pepper in each frame
};

class Sensor {
 public:
  Sensor(const SensorParams& p, uint64_t seed) : p_(p), rng_(seed) {
    gain_.create(p.size, CV_64F);
    offset_.create(p.size, CV_64F);
    const double cx = (p.size.width - 1) / 2.0, cy = (p.size.height - 1) / 2.0;
    const double rmax2 = cx * cx + cy * cy;
    // (1 + r^2/r0^2)^-2 equals corner_vignetting at the corners.
    const double r02 = rmax2 / (1 / std::sqrt(p.corner_vignetting) - 1);
    for (int y = 0; y < p.size.height; ++y) {
      for (int x = 0; x < p.size.width; ++x) {
        const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        const double vignetting = 1 / ((1 + r2 / r02) * (1 + r2 / r02));
        const double illumination = 1 + 0.08 * (x - cx) / cx;  // slowly varying, as the thesis assumes
        const double smooth_gain = 1 + 0.03 * std::sin(x * 0.03) * std::cos(y * 0.02);
        gain_.at<double>(y, x) = vignetting * illumination * smooth_gain * (1 + p.prnu * rng_.gaussian(1.0));
        offset_.at<double>(y, x) = p.offset + 2 * std::sin(y * 0.05) + p.dsnu * rng_.gaussian(1.0);
      }
    }
  }

  // One frame of a flat target of brightness a (0 = lens covered).
  cv::Mat frame(double a) {
    cv::Mat noise(p_.size, CV_64F);
    rng_.fill(noise, cv::RNG::NORMAL, 0.0, p_.noise);
    cv::Mat v = gain_ * a + offset_ + noise;
    cv::Mat out;
    v.convertTo(out, CV_8U);  // rounds and saturates
    cv::Mat hit(p_.size, CV_64F);
    rng_.fill(hit, cv::RNG::UNIFORM, 0.0, 1.0);
    out.setTo(0, hit < p_.impulses / 2);
    out.setTo(255, hit > 1 - p_.impulses / 2);
    return out;
  }

 private:
  SensorParams p_;
  cv::RNG rng_;
  cv::Mat gain_, offset_;
};

// std / mean of an image, as a fraction.
inline double flatness(const cv::Mat& img) {
  cv::Scalar mean, std;
  cv::meanStdDev(img, mean, std);
  return std[0] / mean[0];
}

}  // namespace headtrack::test
