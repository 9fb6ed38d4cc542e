#include "lamstar/layout.hpp"

#include <stdexcept>

#include "headtrack/kernels/ellipse.hpp"

namespace headtrack::lamstar {

const std::array<StripRect, kStrips>& face_strips() {
  static const std::array<StripRect, kStrips> strips = {{
      {0.f, 0.f, 1.f, .28f, "forehead"},
      {0.f, .28f, .5f, .48f, "left eye"},
      {.5f, .28f, 1.f, .48f, "right eye"},
      {0.f, .48f, .33f, .66f, "left cheek"},
      {.33f, .48f, .67f, .66f, "nose"},
      {.67f, .48f, 1.f, .66f, "right cheek"},
      {0.f, .66f, .30f, .84f, "left jaw"},
      {.30f, .66f, .70f, .84f, "mouth"},
      {.70f, .66f, 1.f, .84f, "right jaw"},
      {0.f, .84f, 1.f, 1.01f, "chin"},
  }};
  return strips;
}

WindowLayout::WindowLayout(int w, int h) : w_(w), h_(h) {
  if (w < 8 || h < 8 || w > kMaxWindow || h > kMaxWindow)
    throw std::invalid_argument("LAMSTAR window: 8 to 128 pixels wide and high");
  const std::vector<kernels::Span> ellipse = kernels::ellipse_spans(w, h);
  offsets_.push_back(0);
  for (const StripRect& s : face_strips()) {
    for (const kernels::Span& e : ellipse) {
      const float v = (static_cast<float>(e.y) + .5f) / static_cast<float>(h);
      if (v < s.v0 || v >= s.v1) continue;
      // The run of the ellipse row whose pixel centres fall in [u0, u1).
      int x0 = -1, x1 = -1;
      for (int x = e.x; x < e.x + e.len; ++x) {
        const float u = (static_cast<float>(x) + .5f) / static_cast<float>(w);
        if (u < s.u0 || u >= s.u1) continue;
        if (x0 < 0) x0 = x;
        x1 = x + 1;
      }
      if (x0 < 0) continue;
      spans_.push_back({e.y, x0, x1 - x0});
      for (int x = x0; x < x1; ++x) {
        x2_.push_back(static_cast<int16_t>(2 * x + 1 - w));
        y2_.push_back(static_cast<int16_t>(2 * e.y + 1 - h));
      }
    }
    if (x2_.size() == offsets_.back())
      throw std::invalid_argument(std::string("LAMSTAR window: too small for the strip '") + s.name + "'");
    offsets_.push_back(x2_.size());
  }
  pixels_ = x2_.size();
  if (pixels_ != kernels::span_pixels(ellipse))
    throw std::logic_error("LAMSTAR window: the strips do not cover the ellipse exactly once");
}

}  // namespace headtrack::lamstar
