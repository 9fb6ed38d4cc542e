#include "stereo/plane_refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace headtrack::stereo {

namespace {

// A row sampled at a real x: the linear interpolant, and the linearly interpolated central difference
// as its slope (continuous in x, which Gauss-Newton needs; the interpolant's own slope jumps at every
// pixel). Reads pixels floor(x) - 1 .. floor(x) + 2: the caller checks they exist.
struct Sample {
  float value, slope;
};

inline Sample sample(const uint8_t* row, float x) {
  const int k = static_cast<int>(x);  // x >= 1 (can_sample): truncation is floor, and not a libm call
  const float f = x - static_cast<float>(k);
  const float i0 = row[k - 1], i1 = row[k], i2 = row[k + 1], i3 = row[k + 2];
  return {i1 + f * (i2 - i1), 0.5f * ((1 - f) * (i2 - i0) + f * (i3 - i1))};
}

inline bool can_sample(double x, int cols) {
  const double k = std::floor(x);
  return k >= 1 && k + 2 <= cols - 1;
}

}  // namespace

void xsobel_clipped(const cv::Mat& image, const cv::Rect& roi, int cap, cv::Mat& out) {
  if (image.type() != CV_8UC1 || out.type() != CV_8UC1 || out.size() != roi.size())
    throw std::invalid_argument("xsobel_clipped: CV_8UC1 image and an output of the roi's size expected");
  const int last_x = image.cols - 1, last_y = image.rows - 1;
  for (int y = 0; y < roi.height; ++y) {
    const int yy = roi.y + y;
    const uint8_t* above = image.ptr(std::clamp(yy - 1, 0, last_y));
    const uint8_t* row = image.ptr(std::clamp(yy, 0, last_y));
    const uint8_t* below = image.ptr(std::clamp(yy + 1, 0, last_y));
    uint8_t* o = out.ptr(y);
    for (int x = 0; x < roi.width; ++x) {
      const int xl = std::clamp(roi.x + x - 1, 0, last_x), xr = std::clamp(roi.x + x + 1, 0, last_x);
      const int sobel = (above[xr] - above[xl]) + 2 * (row[xr] - row[xl]) + (below[xr] - below[xl]);
      o[x] = static_cast<uint8_t>(std::clamp(sobel, -cap, cap) + cap);
    }
  }
}

int refine_margin(const PlaneRefineConfig& config, cv::Size window) {
  // The plane moves a sample by at most max_step + max_slope (|u| + |v|) from the integer match,
  // and sampling reads one pixel before and two after.
  return static_cast<int>(
             std::ceil(config.max_step + config.max_slope * 0.5 * (window.width + window.height))) +
         3;
}

PlaneRefineResult refine_plane(const RefineSignal* signals, int count, cv::Size window, int sign,
                               int integer_disparity, double start, const PlaneRefineConfig& config) {
  PlaneRefineResult res;
  if (count < 1 || count > kMaxSignals) return res;
  const double s = sign < 0 ? -1.0 : 1.0;
  const int w = window.width, h = window.height;
  const double u_first = -0.5 * (w - 1), v_first = -0.5 * (h - 1);
  constexpr int N = 3 + kMaxSignals;  // a, gx, gy, one brightness offset per signal
  using Vec = cv::Vec<double, N>;
  using Mat = cv::Matx<double, N, N>;
  Vec p = Vec::all(0);
  p[0] = start;
  Vec accepted = p;
  double accepted_cost = std::numeric_limits<double>::infinity();

  for (int it = 0; it < config.max_iterations; ++it) {
    // Residual of signal c: r = T_c(u, v) - O_c(u + s d(u, v)) - bias_c, d = a + gx u + gy v, so
    // dr/d(a, gx, gy, bias_c) = (G, G u, G v, -1) with G = -s O_c'. Along a row v is fixed: sums over
    // the row in powers of u give the normal equations without an N x N update per pixel.
    Mat H = Mat::zeros();
    Vec g = Vec::all(0);
    double cost = 0;
    for (int y = 0; y < h; ++y) {
      const double v = v_first + y;
      const double step0 = p[0] + p[1] * u_first + p[2] * v;  // the disparity at i = 0
      double gg = 0, ggu = 0, gguu = 0, gr = 0, gur = 0;
      for (int c = 0; c < count; ++c) {
        const RefineSignal& sig = signals[c];
        // Column of pixel i's sample in the other image: linear in i.
        const double x0 = sig.other_col + s * step0, dx = 1 + s * p[1];
        if (!can_sample(x0, sig.other.cols) || !can_sample(x0 + dx * (w - 1), sig.other.cols)) return res;
        const uint8_t* trow = sig.tracked.ptr(y) + sig.tracked_col;
        const uint8_t* orow = sig.other.ptr(y);
        // One row's sums in float (49-ish terms: ample precision), the totals in double.
        const auto bias = static_cast<float>(p[3 + c]), fs = static_cast<float>(s);
        const auto fx0 = static_cast<float>(x0), fdx = static_cast<float>(dx),
                   fu0 = static_cast<float>(u_first);
        float cg = 0, cgg = 0, cggu = 0, cgguu = 0, cgu = 0, cgr = 0, cgur = 0, cr = 0, crr = 0;
        for (int i = 0; i < w; ++i) {
          const float u = fu0 + static_cast<float>(i);
          const Sample o = sample(orow, fx0 + fdx * static_cast<float>(i));
          const float r = static_cast<float>(trow[i]) - o.value - bias;
          const float G = -fs * o.slope, Gu = G * u;
          cgg += G * G, cggu += G * Gu, cgguu += Gu * Gu;
          cg += G, cgu += Gu, cgr += G * r, cgur += Gu * r, cr += r, crr += r * r;
        }
        const double wt = sig.weight;
        gg += wt * cgg, ggu += wt * cggu, gguu += wt * cgguu, gr += wt * cgr, gur += wt * cgur;
        H(0, 3 + c) -= wt * cg, H(1, 3 + c) -= wt * cgu, H(2, 3 + c) -= wt * cg * v;
        H(3 + c, 3 + c) += wt * w;
        g[3 + c] -= wt * cr;
        cost += wt * crr;
      }
      H(0, 0) += gg, H(0, 1) += ggu, H(0, 2) += gg * v;
      H(1, 1) += gguu, H(1, 2) += ggu * v, H(2, 2) += gg * v * v;
      g[0] += gr, g[1] += gur, g[2] += gr * v;
    }
    res.iterations = it + 1;
    // The slope is that of a smoothed interpolant, not the exact derivative of the linear one, so a
    // step can go uphill: such a step is halved, and the last accepted point is the result.
    if (cost > accepted_cost) {
      p = 0.5 * (p + accepted);
      if (std::abs(p[0] - accepted[0]) < config.tolerance) break;
      continue;
    }
    accepted = p;
    accepted_cost = cost;
    for (int c = count; c < kMaxSignals; ++c) H(3 + c, 3 + c) = 1;  // unused offsets stay 0
    for (int r = 1; r < N; ++r)
      for (int c = 0; c < r; ++c) H(r, c) = H(c, r);
    Vec delta;
    if (!cv::solve(H, -g, delta, cv::DECOMP_CHOLESKY)) return res;
    p += delta;
    if (!std::isfinite(p[0]) || std::abs(p[0] - integer_disparity) > config.max_step ||
        std::abs(p[1]) > config.max_slope || std::abs(p[2]) > config.max_slope)
      return res;
    if (std::abs(delta[0]) < config.tolerance) {
      accepted = p;
      break;
    }
  }
  res.ok = true;
  res.disparity = accepted[0];
  res.slope_x = accepted[1];
  res.slope_y = accepted[2];
  return res;
}

}  // namespace headtrack::stereo
