#include "track/front_end.hpp"

#include <algorithm>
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
  out.lazy_ = {};  // a full frame
  if (rectifier_) {
    rectifier_->process(in, out.level[0]);
  } else {
    out.level[0] = in;
  }
}

void CameraFrontEnd::reduce(ImagePyramid& out) const {
  pyramid_.process(out.level[0], std::span<cv::Mat>(out.level.data() + 1, kLevels - 1));
}

cv::Rect unite(const cv::Rect& a, const cv::Rect& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  const int x0 = std::min(a.x, b.x), y0 = std::min(a.y, b.y);
  const int x1 = std::max(a.x + a.width, b.x + b.width), y1 = std::max(a.y + a.height, b.y + b.height);
  return {x0, y0, x1 - x0, y1 - y0};
}

void ImagePyramid::require(int lv, const cv::Rect& r) const {
  if (lazy_.front_end != nullptr) lazy_.front_end->ensure(*this, lv, r);
}

void ImagePyramid::require_all() const {
  if (lazy_.front_end == nullptr) return;
  for (int lv = 0; lv < kLevels; ++lv) lazy_.front_end->ensure(*this, lv, lazy_.front_end->full(lv));
}

cv::Rect ImagePyramid::computed(int lv) const {
  if (lazy_.front_end == nullptr) return {cv::Point(0, 0), level[static_cast<size_t>(lv)].size()};
  return lazy_.valid[static_cast<size_t>(lv)];
}

CameraFrontEnd::WindowWork CameraFrontEnd::areas_for(const LevelAreas& areas) const {
  WindowWork w;
  cv::Rect below;  // what the level above reads of this one
  for (int lv = kLevels - 1; lv >= 0; --lv) {
    const auto i = static_cast<size_t>(lv);
    w.level[i] = unite(areas.level[i] & full(lv), below);
    below = lv > 0 && !w.level[i].empty() ? pyramid_.source_area(w.level[i], lv) : cv::Rect();
  }
  if (!shading_ && !rectifier_) w.level[0] = full(0);  // level 0 is the raw image itself
  w.raw = rectifier_ ? rectifier_->source_area(w.level[0]) : w.level[0];
  return w;
}

const cv::Mat& CameraFrontEnd::shade_areas(const cv::Mat& raw, cv::Mat& scratch,
                                           const WindowWork& work) const {
  if (raw.type() != CV_8UC1 || raw.size() != size_) {
    throw std::invalid_argument("front end: frame is not an 8-bit image of the rig's size");
  }
  if (!shading_) return raw;
  shading_->apply_area(raw, scratch, work.raw);
  return scratch;
}

void CameraFrontEnd::rectify_areas(const cv::Mat& in, ImagePyramid& out, const WindowWork& work) const {
  if (rectifier_) {
    rectifier_->process_area(in, out.level[0], work.level[0]);
  } else {
    out.level[0] = in;
  }
}

void CameraFrontEnd::reduce_areas(ImagePyramid& out, const WindowWork& work) const {
  for (int lv = 1; lv < kLevels; ++lv) {
    const auto i = static_cast<size_t>(lv);
    out.level[i].create(pyramid_.size(lv), CV_8UC1);  // no-op for a buffer of the right size
    if (!work.level[i].empty()) pyramid_.reduce_area(out.level[i - 1], out.level[i], lv, work.level[i]);
  }
}

void CameraFrontEnd::attach(ImagePyramid& out, const cv::Mat& raw, cv::Mat& scratch,
                            const WindowWork& work) const {
  out.lazy_.front_end = this;
  out.lazy_.raw = raw;
  out.lazy_.shaded = &scratch;
  out.lazy_.valid = work.level;
}

void CameraFrontEnd::process_areas(const cv::Mat& raw, cv::Mat& scratch, ImagePyramid& out,
                                   const LevelAreas& areas) const {
  const WindowWork work = areas_for(areas);
  rectify_areas(shade_areas(raw, scratch, work), out, work);
  reduce_areas(out, work);
  attach(out, raw, scratch, work);
}

void CameraFrontEnd::ensure(const ImagePyramid& p, int lv, const cv::Rect& r) const {
  ImagePyramid::Lazy& lazy = p.lazy_;
  const auto i = static_cast<size_t>(lv);
  const cv::Rect want = r & full(lv);
  if (want.empty() || (lazy.valid[i] & want) == want) return;
  // The whole bounding rectangle, so that what is valid stays one rectangle (its old part is
  // computed again, to the same values).
  const cv::Rect need = unite(lazy.valid[i], want);
  if (lv > 0) {
    ensure(p, lv - 1, pyramid_.source_area(need, lv));
    cv::Mat dst = p.level[i];  // a header of the frame's buffer
    pyramid_.reduce_area(p.level[i - 1], dst, lv, need);
  } else {
    const cv::Rect raw_area = rectifier_ ? rectifier_->source_area(need) : need;
    const cv::Mat* in = &lazy.raw;
    if (shading_) {
      shading_->apply_area(lazy.raw, *lazy.shaded, raw_area);
      in = lazy.shaded;
    }
    if (rectifier_) {
      cv::Mat dst = p.level[0];
      rectifier_->process_area(*in, dst, need);
    }
  }
  lazy.valid[i] = need;
}

void CameraFrontEnd::process(const cv::Mat& raw, ImagePyramid& out) {
  rectify(shade(raw, scratch_), out);
  reduce(out);
}

}  // namespace headtrack::track
