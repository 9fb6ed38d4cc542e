#include "track/front_end.hpp"

#include <stdexcept>

namespace headtrack::track {

bool is_identity_remap(const cv::Mat& map_xy, const cv::Mat& map_frac) {
  if (map_xy.type() != CV_16SC2 || map_frac.type() != CV_16UC1 || map_xy.size() != map_frac.size())
    return false;
  for (int y = 0; y < map_xy.rows; ++y) {
    const auto* xy = map_xy.ptr<cv::Vec2s>(y);
    const auto* fr = map_frac.ptr<uint16_t>(y);
    for (int x = 0; x < map_xy.cols; ++x) {
      if (xy[x][0] != x || xy[x][1] != y || fr[x] != 0) return false;
    }
  }
  return true;
}

CameraFrontEnd::CameraFrontEnd(cv::Size size, std::optional<shading::ShadingCorrection> shading,
                               std::optional<rectify::Rectifier> rectifier)
    : size_(size), shading_(std::move(shading)), pyramid_(pyramid::PyramidConfig{size, 1.2, kLevels - 1}) {
  if (shading_ && shading_->size() != size)
    throw std::invalid_argument("front end: shading calibration of another size");
  if (rectifier) {
    if (rectifier->size() != size) throw std::invalid_argument("front end: rectification of another size");
    rectifier_ = std::move(rectifier);
  }
}

const cv::Mat& CameraFrontEnd::shade(const cv::Mat& raw, cv::Mat& scratch) const {
  if (raw.type() != CV_8UC1 || raw.size() != size_) {
    throw std::invalid_argument("front end: frame is not an 8-bit image of the rig's size");
  }
  if (!shading_) return raw;
  shading_->apply(raw, scratch);
  return scratch;
}

void CameraFrontEnd::rectify(const cv::Mat& in, ImagePyramid& out) const {
  if (rectifier_) {
    rectifier_->process(in, out.level[0]);
  } else {
    out.level[0] = in;
  }
}

void CameraFrontEnd::reduce(ImagePyramid& out) const {
  pyramid_.process(out.level[0], std::span<cv::Mat>(out.level.data() + 1, kLevels - 1));
}

void CameraFrontEnd::process(const cv::Mat& raw, ImagePyramid& out) {
  rectify(shade(raw, scratch_), out);
  reduce(out);
}

}  // namespace headtrack::track
