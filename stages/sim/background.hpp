// The scene behind the people, as seen by each camera (radiance, CV_32F, 0..255), rendered once.
#pragma once

#include <array>
#include <opencv2/core.hpp>

#include "sim/rig.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

struct Background {
  std::array<cv::Mat, 2> radiance;  // left, right
  cv::Mat disparity_left;           // CV_32F px in the rig (left x - right x), 0 = unknown; empty if none
  double depth_mm = 0;              // a plane's depth, 0 for other kinds
};

// Throws io::InputError naming the file on a missing or unreadable image or mismatched sizes.
Background render_background(const BackgroundConfig& config, const Rig& rig);

// The depth (mm) of the background's nearest point in the rig, from its disparity; 0 when it has none
// (uniform, or no disparity known). People must stay nearer than this.
double nearest_depth_mm(const Background& background, const Rig& rig);

// Warps a layer (premultiplied radiance and alpha, CV_32F) by x' = a x + tx, y' = a y + ty into the
// destination images (CV_32F radiance "over" composition; labels set to `label` where alpha >= 0.5 if
// `labels` is not null). Only the layer's bounding box is touched.
void composite_layer(const cv::Mat& premul, const cv::Mat& alpha, double a, double tx, double ty,
                     cv::Mat& radiance, cv::Mat* labels, uchar label);
// The same for any affine map from layer pixels to destination pixels (a rotated layer: in-plane roll).
void composite_layer(const cv::Mat& premul, const cv::Mat& alpha, const cv::Matx23d& m, cv::Mat& radiance,
                     cv::Mat* labels, uchar label);

}  // namespace headtrack::sim
