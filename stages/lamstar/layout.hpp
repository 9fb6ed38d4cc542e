// The LAMSTAR detector's input window (thesis 6.9): the face window of the image reduced (or enlarged)
// to the internal detection window, 64 x 85 in the thesis, masked by its inscribed ellipse and cut into
// strips, each a sub-pattern fed to its own SOM module (6.6, eq. 6.3).
//
// The strips: the thesis's Figure 6.6 draws "non-parallel strips that cover local features" but the text
// gives neither their shapes nor their places. Ours are ten feature regions of a frontal face in the
// window's normalized coordinates (u = x / W, v = y / H), bands of rows cut across at different places:
//   forehead   v in [0, .28)               1 strip
//   eyes       v in [.28, .48)             left | right eye           (cut at u = .5)
//   nose       v in [.48, .66)             left cheek | nose | right cheek   (u = .33, .67)
//   mouth      v in [.66, .84)             left jaw | mouth | right jaw      (u = .30, .70)
//   chin       v in [.84, 1]               1 strip
// A pixel belongs to the strip that holds its centre ((x + .5) / W, (y + .5) / H); together the strips
// cover the ellipse exactly once. The sub-vectors are the strips' pixels in row-major order, strip after
// strip: the gathered window is the concatenation x = [x^1 ... x^10] of eq. 6.3.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::lamstar {

// One strip in normalized window coordinates: [u0, u1) x [v0, v1).
struct StripRect {
  float u0, v0, u1, v1;
  const char* name;
};

inline constexpr size_t kStrips = 10;
const std::array<StripRect, kStrips>& face_strips();

// The thesis's internal detection window.
inline constexpr int kThesisWindowW = 64;
inline constexpr int kThesisWindowH = 85;
// The largest internal window: its sums stay within 32 bits (preprocess.cpp) and its strips within the
// dot-product kernel's range.
inline constexpr int kMaxWindow = 128;

class WindowLayout {
 public:
  // The ellipse of a W x H window (8 <= W, H <= kMaxWindow) cut into the face strips. std::invalid_argument
  // on a window too small for every strip to hold a pixel.
  WindowLayout(int w, int h);

  int width() const { return w_; }
  int height() const { return h_; }
  size_t pixels() const { return pixels_; }  // inside the ellipse: the gathered vector's length
  size_t strips() const { return offsets_.size() - 1; }
  size_t strip_offset(size_t i) const { return offsets_[i]; }
  size_t strip_length(size_t i) const { return offsets_[i + 1] - offsets_[i]; }
  // The gather spans, strip after strip (kernels::Table::gather order).
  const std::vector<kernels::Span>& spans() const { return spans_; }
  // Each gathered pixel's position relative to the window centre, doubled so that it is an integer:
  // X = 2x + 1 - W, Y = 2y + 1 - H (the ellipse is symmetric: both sum to zero over the pixels).
  const std::vector<int16_t>& x2() const { return x2_; }
  const std::vector<int16_t>& y2() const { return y2_; }

 private:
  int w_, h_;
  size_t pixels_ = 0;
  std::vector<kernels::Span> spans_;
  std::vector<size_t> offsets_;
  std::vector<int16_t> x2_, y2_;
};

}  // namespace headtrack::lamstar
