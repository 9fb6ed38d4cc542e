#include "stereo/stereo_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace headtrack::stereo {

namespace {

// Offset of the minimum from the middle of three equally spaced costs, in units of their spacing.
double equiangular(double cm, double c0, double cp) {
  const double den = 2.0 * std::max(cm - c0, cp - c0);
  return den > 0 ? std::clamp((cm - cp) / den, -0.5, 0.5) : 0.0;
}

double parabola(double cm, double c0, double cp) {
  const double den = 2.0 * (cm - 2.0 * c0 + cp);
  return den > 0 ? std::clamp((cm - cp) / den, -0.5, 0.5) : 0.0;
}

void check_image(const cv::Mat& m, const char* name) {
  if (m.type() != CV_8UC1)
    throw std::invalid_argument(std::string("stereo matcher: ") + name + " image is not CV_8UC1");
}

}  // namespace

const char* to_string(Subpixel method) {
  switch (method) {
    case Subpixel::None:
      return "none";
    case Subpixel::Parabola:
      return "parabola";
    case Subpixel::Equiangular:
      return "equiangular";
    case Subpixel::Plane:
      return "plane";
  }
  return "?";
}

const char* to_string(Reject reason) {
  switch (reason) {
    case Reject::None:
      return "ok";
    case Reject::OutsideImage:
      return "outside image";
    case Reject::Flat:
      return "flat";
    case Reject::RangeEdge:
      return "minimum at range edge";
    case Reject::Ambiguous:
      return "ambiguous";
  }
  return "?";
}

StereoMatcher::StereoMatcher(const MatcherConfig& config, const kernels::Table& kernels)
    : config_(config), kernels_(&kernels) {
  if (config.max_window_width < 2 || config.max_window_height < 1) {
    throw std::invalid_argument("stereo matcher: the window must be at least 2 x 1 pixels");
  }
  if (config.max_disparity < config.min_disparity) {
    throw std::invalid_argument("stereo matcher: max_disparity is below min_disparity");
  }
  if (static_cast<uint64_t>(config.max_window_width) * static_cast<uint64_t>(config.max_window_height) >
      16843009u) {
    throw std::invalid_argument("stereo matcher: the window is too large for 32-bit SAD sums");
  }
  if (!(config.uniqueness >= 0 && config.uniqueness < 1)) {
    throw std::invalid_argument("stereo matcher: uniqueness must be in [0, 1)");
  }
  const PlaneRefineConfig& pc = config.plane;
  if (pc.max_iterations < 1 || !(pc.max_step > 0) || !(pc.max_slope >= 0) || !(pc.intensity_weight >= 0) ||
      !(pc.gradient_weight >= 0) || !(pc.intensity_weight + pc.gradient_weight > 0) || pc.gradient_cap < 1 ||
      pc.gradient_cap > 127) {
    throw std::invalid_argument(
        "stereo matcher: plane refinement needs max_iterations >= 1, max_step > 0, max_slope >= 0, "
        "non-negative weights not both 0, and gradient_cap in [1, 127]");
  }
  const int64_t range = static_cast<int64_t>(config.max_disparity) - config.min_disparity + 1;
  if (range > 65536) throw std::invalid_argument("stereo matcher: the disparity range is over 65536 pixels");
  costs_.resize(static_cast<size_t>(range));
  const cv::Size max_window(config.max_window_width, config.max_window_height);
  grad_margin_ = refine_margin(config.plane, max_window);
  grad_window_.create(max_window, CV_8UC1);
  grad_other_.create(max_window.height, max_window.width + 2 * grad_margin_, CV_8UC1);
}

cv::Rect StereoMatcher::read_area(Side tracked, const cv::Rect& window, int d_min, int d_max) const {
  const int lo = std::max(d_min, config_.min_disparity), hi = std::min(d_max, config_.max_disparity);
  if (hi < lo) return {};
  const int reach = grad_margin_ + 2;  // the strip around the match and the Sobel's neighbours
  const int x0 = tracked == Side::kLeft ? window.x - hi : window.x + lo;  // the candidates' left edges
  const int x1 = tracked == Side::kLeft ? window.x - lo : window.x + hi;
  return {x0 - reach, window.y - 1, x1 - x0 + window.width + 2 * reach, window.height + 2};
}

Match StereoMatcher::match_around(const cv::Mat& left, const cv::Mat& right, Side tracked,
                                  const cv::Rect& window, double predicted, int margin) {
  const int centre = static_cast<int>(std::lround(predicted));
  return match(left, right, tracked, window, centre - margin, centre + margin);
}

double StereoMatcher::refine(const cv::Mat& tracked_img, const cv::Mat& other, Side tracked,
                             const cv::Rect& window, Match& m, double start) {
  // The intensity rows as they are; the gradient images of the window and of the other image's rows
  // around the integer match, as far as the image goes (the refinement fails, and the start is kept,
  // where it would sample outside).
  const int sign = tracked == Side::kLeft ? -1 : 1;
  const int match_x = window.x + sign * m.integer_disparity;  // the match's left edge
  const int x0 = std::max(0, match_x - grad_margin_);
  const int x1 = std::min(other.cols, match_x + window.width + grad_margin_);
  cv::Mat win = grad_window_(cv::Rect(0, 0, window.width, window.height));
  cv::Mat strip = grad_other_(cv::Rect(0, 0, x1 - x0, window.height));
  const PlaneRefineConfig& pc = config_.plane;
  RefineSignal signals[kMaxSignals];
  int n = 0;
  if (pc.intensity_weight > 0) {
    signals[n++] = {tracked_img.rowRange(window.y, window.y + window.height), window.x,
                    other.rowRange(window.y, window.y + window.height), window.x, pc.intensity_weight};
  }
  if (pc.gradient_weight > 0) {
    xsobel_clipped(tracked_img, window, pc.gradient_cap, win);
    xsobel_clipped(other, cv::Rect(x0, window.y, x1 - x0, window.height), pc.gradient_cap, strip);
    signals[n++] = {win, 0, strip, window.x - x0, pc.gradient_weight};
  }
  const PlaneRefineResult r = refine_plane(signals, n, window.size(), sign, m.integer_disparity, start, pc);
  m.plane_fit = r.ok;
  return r.ok ? r.disparity : start;
}

Match StereoMatcher::match(const cv::Mat& left, const cv::Mat& right, Side tracked, const cv::Rect& window,
                           int d_min, int d_max) {
  check_image(left, "left");
  check_image(right, "right");
  if (left.size() != right.size())
    throw std::invalid_argument("stereo matcher: left and right differ in size");
  if (window.width > config_.max_window_width || window.height > config_.max_window_height) {
    throw std::invalid_argument("stereo matcher: the window is larger than the configured maximum");
  }
  Match m;
  const cv::Mat& ref_img = tracked == Side::kLeft ? left : right;
  const cv::Mat& other = tracked == Side::kLeft ? right : left;
  const int x = window.x, y = window.y, w = window.width, h = window.height;
  if (w < 2 || h < 1 || x < 0 || y < 0 || x + w > ref_img.cols || y + h > ref_img.rows) return m;

  // Candidates whose block lies inside the other image.
  int lo = std::max(d_min, config_.min_disparity);
  int hi = std::min(d_max, config_.max_disparity);
  if (tracked == Side::kLeft) {  // right block at x - d
    lo = std::max(lo, x + w - other.cols);
    hi = std::min(hi, x);
  } else {  // left block at x + d
    lo = std::max(lo, -x);
    hi = std::min(hi, other.cols - w - x);
  }
  m.searched_min = lo;
  m.searched_max = hi;
  if (hi < lo) return m;
  const int n = hi - lo + 1;

  const uint8_t* ref = ref_img.ptr(y) + x;
  const auto ref_stride = static_cast<ptrdiff_t>(ref_img.step);
  const auto other_stride = static_cast<ptrdiff_t>(other.step);
  // costs_[i] is the SAD at disparity lo + i.
  if (tracked == Side::kLeft) {
    // sad_run walks the right image rightwards from x - hi: k = 0 is disparity hi.
    kernels_->sad_run(ref, ref_stride, other.ptr(y) + (x - hi), other_stride, w, h, n, costs_.data());
    std::reverse(costs_.begin(), costs_.begin() + n);
  } else {
    kernels_->sad_run(ref, ref_stride, other.ptr(y) + (x + lo), other_stride, w, h, n, costs_.data());
  }

  // Texture: mean |I(x+1) - I(x)| over the window, the SAD of the window against itself moved by 1.
  m.texture = static_cast<double>(kernels_->block_sad(ref, ref_stride, ref + 1, ref_stride, w - 1, h)) /
              (static_cast<double>(w - 1) * h);

  const auto* c = costs_.data();
  const int i0 = static_cast<int>(std::min_element(c, c + n) - c);  // first of equal minima
  m.integer_disparity = lo + i0;
  m.best_sad = c[i0];
  m.cost_percent = 100.0 * c[i0] / (255.0 * w * h);
  // The best other valley: a local minimum of the curve more than 1 px from the best.
  uint32_t second = UINT32_MAX;
  for (int i = 0; i < n; ++i) {
    if (std::abs(i - i0) <= 1) continue;
    const bool local = (i == 0 || c[i] <= c[i - 1]) && (i == n - 1 || c[i] <= c[i + 1]);
    if (local) second = std::min(second, c[i]);
  }
  m.second_sad = second;
  m.uniqueness = second == UINT32_MAX ? 1.0 : (second == 0 ? 0.0 : 1.0 - static_cast<double>(c[i0]) / second);

  double d = m.integer_disparity;
  if (m.texture < config_.min_texture) {
    m.reject = Reject::Flat;
  } else if (n < 3 || i0 == 0 || i0 == n - 1) {
    m.reject = Reject::RangeEdge;
  } else if (m.uniqueness < config_.uniqueness) {
    m.reject = Reject::Ambiguous;
  } else {
    m.reject = Reject::None;
    const double cm = c[i0 - 1], c0 = c[i0], cp = c[i0 + 1];
    switch (config_.subpixel) {
      case Subpixel::None:
        break;
      case Subpixel::Parabola:
        d += parabola(cm, c0, cp);
        break;
      case Subpixel::Equiangular:
        d += equiangular(cm, c0, cp);
        break;
      case Subpixel::Plane:
        d = refine(ref_img, other, tracked, window, m, d + equiangular(cm, c0, cp));
        break;
    }
  }
  m.disparity = d;
  m.x_left = tracked == Side::kLeft ? x : x + d;
  m.x_right = tracked == Side::kLeft ? x - d : x;
  return m;
}

}  // namespace headtrack::stereo
