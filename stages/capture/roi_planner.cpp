#include "capture/roi_planner.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace headtrack::capture {

namespace {

bool contains(const cv::Rect& outer, const cv::Rect& inner) {
  return (outer & inner) == inner;
}

// The rectangle of [x0, x1) x [y0, y1) in doubles, rounded outwards.
cv::Rect outward(double x0, double y0, double x1, double y1) {
  const int ix0 = static_cast<int>(std::floor(x0)), iy0 = static_cast<int>(std::floor(y0));
  const int ix1 = static_cast<int>(std::ceil(x1)), iy1 = static_cast<int>(std::ceil(y1));
  return {ix0, iy0, std::max(0, ix1 - ix0), std::max(0, iy1 - iy0)};
}

bool fits(cv::Size outer, cv::Size inner) {
  return inner.width <= outer.width && inner.height <= outer.height;
}

// A rectangle of `size` (which `need` fits in) containing `need`, centred on it where the frame allows.
cv::Rect place_around(cv::Size size, const cv::Rect& need, cv::Size frame) {
  const auto axis = [](int length, int need_begin, int need_length, int frame_length) {
    const int centred = need_begin - (length - need_length) / 2;
    const int lo = std::max(0, need_begin + need_length - length);  // still reaches the need's end
    const int hi = std::min(need_begin, frame_length - length);     // still starts before the need
    return std::clamp(centred, lo, std::max(lo, hi));
  };
  return {axis(size.width, need.x, need.width, frame.width),
          axis(size.height, need.y, need.height, frame.height), size.width, size.height};
}

}  // namespace

RectifiedToRaw::RectifiedToRaw(const cv::Mat& map_x, const cv::Mat& map_y) {
  if (map_x.empty()) return;
  if (map_x.type() == CV_32FC1 && map_y.type() == CV_32FC1) {
    x_ = map_x;
    y_ = map_y;
  } else {
    cv::convertMaps(map_x, map_y, x_, y_, CV_32FC1);
  }
}

cv::Rect RectifiedToRaw::map(const cv::Rect& rectified, cv::Size raw) const {
  const cv::Rect frame({0, 0}, raw);
  if (x_.empty()) return rectified & frame;
  const cv::Rect r = rectified & cv::Rect({0, 0}, x_.size());
  if (r.empty()) return {};
  // The rectification is smooth: its bounding box is that of the rectangle's border.
  float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
  auto take = [&](int u, int v) {
    const float x = x_.at<float>(v, u), y = y_.at<float>(v, u);
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  for (int u = r.x; u < r.br().x; ++u) {
    take(u, r.y);
    take(u, r.br().y - 1);
  }
  for (int v = r.y; v < r.br().y; ++v) {
    take(r.x, v);
    take(r.br().x - 1, v);
  }
  // One pixel more on each side: remap interpolates between neighbours.
  return outward(x0 - 1, y0 - 1, x1 + 2, y1 + 2) & frame;
}

RoiPlanner::RoiPlanner(const RoiPlannerOptions& options, RectifiedToRaw left, RectifiedToRaw right)
    : options_(options), left_(std::move(left)), right_(std::move(right)), current_(full_frame()) {}

StereoRegions RoiPlanner::full_frame() const {
  return {cv::Rect({0, 0}, options_.frame), cv::Rect({0, 0}, options_.frame)};
}

StereoRegions RoiPlanner::needed(const FaceObservation& face, cv::Point2d velocity,
                                 double disparity_velocity) const {
  // The search area of the tracked image around the face now and around the predicted face.
  const double hx = 1.5 * face.window.width, hy = 1.5 * face.window.height;
  const cv::Point2d p = face.centre + static_cast<double>(options_.lead_frames) * velocity;
  const double x0 = std::min(face.centre.x, p.x) - hx, x1 = std::max(face.centre.x, p.x) + hx;
  const double y0 = std::min(face.centre.y, p.y) - hy, y1 = std::max(face.centre.y, p.y) + hy;
  // The other image: the same rows, shifted by every disparity of the range (x_right = x_left - d).
  double dmin = options_.min_disparity, dmax = options_.max_disparity;
  if (face.disparity > 0) {
    const double spread =
        options_.disparity_margin + std::abs(disparity_velocity) * static_cast<double>(options_.lead_frames);
    dmin = std::max(dmin, face.disparity - spread);
    dmax = std::min(dmax, face.disparity + spread);
    if (dmin > dmax) dmin = dmax = face.disparity;  // a match outside the range: trust the match
  }
  const cv::Rect left_rect =
      face.left_tracked ? outward(x0, y0, x1, y1) : outward(x0 + dmin, y0, x1 + dmax, y1);
  const cv::Rect right_rect =
      face.left_tracked ? outward(x0 - dmax, y0, x1 - dmin, y1) : outward(x0, y0, x1, y1);
  StereoRegions out{left_.map(left_rect, options_.frame), right_.map(right_rect, options_.frame)};
  // Both cameras read the same rows, so every rectified row has its partner in the other frame.
  const int top = std::min(out.left.y, out.right.y);
  const int bottom = std::max(out.left.br().y, out.right.br().y);
  out.left = cv::Rect(out.left.x, top, out.left.width, bottom - top);
  out.right = cv::Rect(out.right.x, top, out.right.width, bottom - top);
  return out;
}

StereoRegions RoiPlanner::update(const FaceObservation& face) {
  if (!face.located || face.window.width <= 0 || face.window.height <= 0) {
    previous_.reset();
    current_ = full_frame();
    return current_;
  }
  cv::Point2d velocity{0, 0};
  double disparity_velocity = 0;
  if (previous_ && previous_->left_tracked == face.left_tracked) {
    velocity = face.centre - previous_->centre;
    if (face.disparity > 0 && previous_->disparity > 0)
      disparity_velocity = face.disparity - previous_->disparity;
  }
  previous_ = face;
  const StereoRegions need = needed(face, velocity, disparity_velocity);
  if (need.left.empty() || need.right.empty()) {  // the face's area lies outside a frame
    current_ = full_frame();
    return current_;
  }
  const cv::Rect frame({0, 0}, options_.frame);
  const int m = options_.margin_px;
  const StereoRegions fresh{
      cv::Rect(need.left.x - m, need.left.y - m, need.left.width + 2 * m, need.left.height + 2 * m) & frame,
      cv::Rect(need.right.x - m, need.right.y - m, need.right.width + 2 * m, need.right.height + 2 * m) &
          frame};
  // (The full frame contains everything, but is not a region to keep while the face is held.)
  if (current_ == full_frame()) {
    current_ = fresh;
    return current_;
  }
  const double ratio = std::max(1.0, options_.max_area_ratio);
  const bool oversized = static_cast<double>(current_.left.area()) > ratio * fresh.left.area() ||
                         static_cast<double>(current_.right.area()) > ratio * fresh.right.area();
  if (oversized) {
    current_ = fresh;
    return current_;
  }
  if (contains(current_.left, need.left) && contains(current_.right, need.right)) return current_;
  if (fits(current_.left.size(), need.left.size()) && fits(current_.right.size(), need.right.size())) {
    // A move: the same sizes around the need. Both regions keep the same rows (the needs share theirs,
    // and both regions have one height).
    current_.left = place_around(current_.left.size(), need.left, options_.frame);
    current_.right = place_around(current_.right.size(), need.right, options_.frame);
    return current_;
  }
  current_ = fresh;
  return current_;
}

std::optional<StereoRegions> RegionRequests::observe(const FaceObservation& face) {
  const StereoRegions r = planner_.update(face);
  if (r == wanted_) return std::nullopt;
  const StereoRegions full = planner_.full_frame();
  if (r != full && wanted_ != full && r.left.size() == wanted_.left.size() &&
      r.right.size() == wanted_.right.size())
    ++stats_.moves;
  wanted_ = r;
  ++stats_.changes;
  if (r == full) ++stats_.full_frame_returns;
  return r;
}

}  // namespace headtrack::capture
