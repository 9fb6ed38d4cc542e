// Stereo matching of the face window along the epipolar line (thesis 5.2 (11)): SAD block matching
// of the tracked image's window against the other rectified image, on the same rows, over a
// disparity range; sub-pixel refinement; rejection of flat and ambiguous matches.
//
// Conventions (rectified pair, the right camera to the right of the left one, as cv::stereoRectify
// makes it): disparity d = x_left - x_right >= 0, larger for nearer points, z = b f / d.
// - Tracking in the LEFT image, window at x: the match is at x - d in the right image.
// - Tracking in the RIGHT image, window at x: the match is at x + d in the left image.
// The result always carries d in this one sign convention and the window's x in both images, so
// triangulation (triangulation.hpp) is the same for both sides: it takes the left image's x.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "base/vocabulary.hpp"
#include "headtrack/kernels/kernels.hpp"
#include "stereo/plane_refine.hpp"

namespace headtrack::stereo {

using headtrack::Side;

// How the integer minimum of the SAD curve is refined to a sub-pixel disparity. Equiangular is the
// default: on synthetic sub-pixel shifts its worst error is 0.02-0.03 px against the parabola's 0.11,
// and on the Middlebury face windows (tests/stereo) it meets the 0.25 px goal on all four pairs at
// about 1 us a match. Plane costs a few hundred times more (a Gauss-Newton fit over the window) and
// is the most accurate where the surface is a plane (teddy, planar supports: 0.010 px against
// equiangular's 0.041 and StereoBM's 0.023), but not on curved ones or against rounded ground truth,
// where it gains nothing (bench/RESULTS.md, stereo section).
enum class Subpixel {
  None,         // the integer minimum
  Parabola,     // parabola through the three SADs around the minimum (suits SSD-like, smooth costs)
  Equiangular,  // two lines of opposite slope through them (Shimizu & Okutomi 2001; suits SAD, whose
                // curve is V-shaped near its minimum; also what cv::StereoBM does)
  Plane  // from the equiangular estimate, Gauss-Newton on the interpolated SSD of the intensity and the
         // gradient, the disparity a plane over the window (plane_refine.hpp); equiangular where it
         // does not converge
};

const char* to_string(Subpixel method);

struct MatcherConfig {
  // The largest window that will be matched: larger ones are refused, and the 32-bit bound of the
  // SAD sums is checked for it once, at construction.
  int max_window_width = 96;
  int max_window_height = 160;
  // The full disparity range [min_disparity, max_disparity] (pixels): what a request without a
  // prediction searches, and the bounds every request is clipped to.
  int min_disparity = 0;
  int max_disparity = 64;
  Subpixel subpixel = Subpixel::Equiangular;
  PlaneRefineConfig plane;  // Subpixel::Plane's iterations and bounds
  // Flat windows: the tracked window's mean |horizontal gradient| (grey levels per pixel) below this
  // is rejected: SAD has nothing to lock on.
  double min_texture = 2.0;
  // Ambiguous matches: the best SAD must be below the best SAD of any other valley of the cost
  // curve (a local minimum more than 1 px away) by this fraction: 1 - best / second >= uniqueness
  // (0.10: at least 10 % lower; StereoBM's uniquenessRatio 15 is a similar rule at about 0.13).
  double uniqueness = 0.10;
};

enum class Reject : uint8_t {
  None,
  OutsideImage,  // the window, or every candidate of the range, leaves the image
  Flat,          // below min_texture
  RangeEdge,     // the minimum is at an end of the searched range: the true one may lie beyond
  Ambiguous,     // another valley of the cost curve is nearly as good
};

const char* to_string(Reject reason);

struct Match {
  Reject reject = Reject::OutsideImage;
  bool ok() const { return reject == Reject::None; }
  double disparity = 0;       // sub-pixel, d = x_left - x_right
  int integer_disparity = 0;  // the integer SAD minimum
  double x_left = 0;          // the window's left edge in the left image (sub-pixel)
  double x_right = 0;         // and in the right image
  uint32_t best_sad = 0;      // at the integer minimum
  uint32_t second_sad = 0;    // the best other valley (UINT32_MAX when there is none)
  double cost_percent = 100;  // best_sad / (w h 255) * 100: the thesis's confidence, 0 is perfect
  double uniqueness = 0;      // 1 - best_sad / second_sad: 0 ambiguous, 1 unique
  double texture = 0;         // the tracked window's mean |horizontal gradient|
  bool plane_fit = false;     // Subpixel::Plane converged (false: the equiangular estimate is used)
  int searched_min = 0;       // the range actually searched after clipping
  int searched_max = -1;
};

class StereoMatcher {
 public:
  explicit StereoMatcher(const MatcherConfig& config, const kernels::Table& kernels = kernels::active());

  const MatcherConfig& config() const { return config_; }

  // Matches `window` (in the `tracked` image) against the other image over disparities
  // [d_min, d_max] (clipped to the configured range and to the image). left and right: CV_8UC1
  // rectified images of one size, any row stride. No allocation: the cost buffer was sized at
  // construction (a window larger than configured throws std::invalid_argument, as do images of
  // wrong type or size).
  Match match(const cv::Mat& left, const cv::Mat& right, Side tracked, const cv::Rect& window, int d_min,
              int d_max);
  // Every pixel of the other image that match(., ., tracked, window, d_min, d_max) can read (the
  // candidates' blocks, the refinement's gradient strip and its neighbours; not clipped to the image).
  cv::Rect read_area(Side tracked, const cv::Rect& window, int d_min, int d_max) const;
  // Over the full configured range.
  Match match(const cv::Mat& left, const cv::Mat& right, Side tracked, const cv::Rect& window) {
    return match(left, right, tracked, window, config_.min_disparity, config_.max_disparity);
  }
  // Around a predicted disparity: [round(predicted) - margin, round(predicted) + margin].
  Match match_around(const cv::Mat& left, const cv::Mat& right, Side tracked, const cv::Rect& window,
                     double predicted, int margin);

  // The SAD of every disparity of the last match, index 0 = Match::searched_min (for inspection).
  const uint32_t* last_costs() const { return costs_.data(); }

 private:
  // Subpixel::Plane: the refined disparity, or `start` where the refinement does not converge.
  double refine(const cv::Mat& tracked_img, const cv::Mat& other, Side tracked, const cv::Rect& window,
                Match& m, double start);

  MatcherConfig config_;
  const kernels::Table* kernels_;
  std::vector<uint32_t> costs_;
  // Subpixel::Plane's signals, sized at construction: the tracked window's gradient image and the
  // other image's around the match (the window plus refine_margin on each side).
  cv::Mat grad_window_, grad_other_;
  int grad_margin_ = 0;
};

}  // namespace headtrack::stereo
