// Image-domain sub-pixel refinement of a window's disparity: Gauss-Newton (1-D Lucas-Kanade along the
// rows of a rectified pair) on the sum of squared differences between the tracked window and the
// linearly interpolated other image, with the disparity a plane over the window,
//   d(u, v) = a + gx u + gy v   (u, v: pixel offsets from the window centre),
// and a brightness offset per compared signal. The result is a, the plane at the window centre.
//
// Why: the fits of three integer costs (equiangular, parabola) see the cost at integer shifts only,
// and on a surface that is not fronto-parallel a fixed-shape window has no exact match at any shift,
// so the best shift is a texture-weighted average of the window's disparities rather than the
// centre's. The plane follows the slant.
//
// Signals: the intensity (brightness constancy) and the clipped x-Sobel of cv::StereoBM (gradient
// constancy, insensitive to shading and to brightness differences between the cameras), summed
// with weights, as in variational optical flow (Brox et al. 2004). Measured on the Middlebury face
// windows (tests/stereo, bench/RESULTS.md): intensity alone is best on planar texture (venus) and
// worst on the curved mask of cones; the gradient alone the reverse; both together are never the
// worst of the three.
//
// The tracked window is sampled at its own pixels (its support does not move); only the other image
// is interpolated. The slope used is the interpolated central difference (continuous, unlike the
// linear interpolant's own), so a Gauss-Newton step can go uphill: such steps are halved.
#pragma once

#include <opencv2/core.hpp>

namespace headtrack::stereo {

struct PlaneRefineConfig {
  int max_iterations = 8;
  double tolerance = 1e-3;  // stop when the centre disparity moves by less (pixels)
  // How far the refined centre disparity may move from the integer minimum before the refinement
  // counts as diverged (the integer search already placed it within about half a pixel).
  double max_step = 1.0;
  // The steepest slope accepted (pixels of disparity per pixel): a face is a few pixels deep in
  // disparity across its window; steeper fits are driven by noise.
  double max_slope = 0.2;
  // The signals compared (a weight of 0 leaves one out; at least one must be positive).
  double intensity_weight = 1.0;
  double gradient_weight = 1.0;
  int gradient_cap = 31;  // the x-Sobel's clipping: cv::StereoBM's default preFilterCap
};

struct PlaneRefineResult {
  bool ok = false;       // false: the samples left the image or strip, no texture (singular), or diverged
  double disparity = 0;  // at the window centre
  double slope_x = 0;    // gx, gy of the plane
  double slope_y = 0;
  int iterations = 0;
};

// The clipped x-Sobel of `roi` of a CV_8UC1 image into out (CV_8UC1, roi.size(); its data must
// already be allocated so that this allocates nothing): clamp(sobel_x, -cap, cap) + cap. Pixels
// outside the image are the nearest edge pixel.
void xsobel_clipped(const cv::Mat& image, const cv::Rect& roi, int cap, cv::Mat& out);

// The columns of the other image a refinement may sample around the integer match, on each side of
// the window: what the caller must put in `other` below.
int refine_margin(const PlaneRefineConfig& config, cv::Size window);

// One signal compared by the refinement (the intensity, the gradient image): `tracked` holds the
// window's rows, the window's left edge at column tracked_col; `other` holds the same rows of the other
// image, where the window's left edge at zero disparity is column other_col. A point at column i of the
// window is at other_col + i + sign * d in `other`.
struct RefineSignal {
  cv::Mat tracked;
  int tracked_col = 0;
  cv::Mat other;
  int other_col = 0;
  double weight = 1;  // of its squared differences in the sum
};

constexpr int kMaxSignals = 2;

// Refines the disparity of a window of `window` size over the signals (sign -1 when the left image
// is tracked, +1 when the right one is; d = x_left - x_right), from disparity `start` (e.g. the
// equiangular fit of the integer minimum `integer_disparity`). No allocation.
PlaneRefineResult refine_plane(const RefineSignal* signals, int count, cv::Size window, int sign,
                               int integer_disparity, double start, const PlaneRefineConfig& config);

}  // namespace headtrack::stereo
