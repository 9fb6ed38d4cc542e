#include "headtrack/kernels/ellipse.hpp"

#include <cmath>

namespace headtrack::kernels {

std::vector<Span> ellipse_spans(int w, int h) {
  std::vector<Span> spans;
  if (w <= 0 || h <= 0) return spans;
  const double a = w / 2.0;
  const double b = h / 2.0;
  for (int y = 0; y < h; ++y) {
    const double dy = (y + 0.5 - b) / b;
    const double r = 1.0 - dy * dy;
    if (r < 0) continue;
    // Pixels whose centre satisfies |x + 0.5 - a| <= a * sqrt(r).
    const double half = a * std::sqrt(r);
    const int x0 = static_cast<int>(std::ceil(a - half - 0.5));
    const int x1 = static_cast<int>(std::floor(a + half - 0.5));
    const int lo = x0 < 0 ? 0 : x0;
    const int hi = x1 > w - 1 ? w - 1 : x1;
    if (hi >= lo) spans.push_back({y, lo, hi - lo + 1});
  }
  return spans;
}

size_t span_pixels(const std::vector<Span>& spans) {
  size_t n = 0;
  for (const Span& s : spans) n += static_cast<size_t>(s.len);
  return n;
}

}  // namespace headtrack::kernels
