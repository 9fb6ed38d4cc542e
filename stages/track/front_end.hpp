// The per-camera part of a frame, before the tracker (DESIGN.md, "The graph"): shading correction
// (thesis 4.2.3), rectification (4.3) and the 1.2 pyramid (5.2 (3)). Left and right run it
// independently, so the engine runs the two cameras in parallel.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>

#include "pyramid/pyramid.hpp"
#include "rectify/rectifier.hpp"
#include "shading/shading_correction.hpp"

namespace headtrack::track {

inline constexpr int kLevels = 3;  // the image and two reductions by 1.2

// One camera's images of one frame: level 0 (rectified, corrected) and its two reductions.
struct ImagePyramid {
  std::array<cv::Mat, kLevels> level;
};

class CameraFrontEnd {
 public:
  // Rectification is skipped when the maps are the identity (the simulator's ideal rig): a copy
  // with no change costs 0.13 ms a frame for nothing.
  CameraFrontEnd(cv::Size size, std::optional<shading::ShadingCorrection> shading,
                 std::optional<rectify::Rectifier> rectifier);

  cv::Size size() const { return size_; }
  const pyramid::Pyramid& pyramid() const { return pyramid_; }
  bool rectifies() const { return rectifier_.has_value(); }
  bool corrects_shading() const { return shading_.has_value(); }

  // raw: CV_8UC1 of size(). Fills out.level[0..2]; buffers already of the right size are written in
  // place. When neither shading nor rectification applies, level 0 is raw itself (no copy).
  // The same as shade(), then rectify(), then reduce(): the engine calls the three itself to stamp
  // each stage's latency.
  void process(const cv::Mat& raw, ImagePyramid& out);

  // Shading correction into `scratch` (returned), or raw itself without a shading calibration.
  const cv::Mat& shade(const cv::Mat& raw, cv::Mat& scratch) const;
  // Rectification of `in` into out.level[0], or out.level[0] = in (a header) when none applies.
  void rectify(const cv::Mat& in, ImagePyramid& out) const;
  // Levels 1 and 2 from level 0.
  void reduce(ImagePyramid& out) const;

 private:
  cv::Size size_;
  std::optional<shading::ShadingCorrection> shading_;
  std::optional<rectify::Rectifier> rectifier_;
  pyramid::Pyramid pyramid_;
  cv::Mat scratch_;
};

// True when the fixed-point maps (CV_16SC2 + CV_16UC1) send every pixel to itself.
bool is_identity_remap(const cv::Mat& map_xy, const cv::Mat& map_frac);

}  // namespace headtrack::track
