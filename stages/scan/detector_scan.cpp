#include "scan/detector_scan.hpp"

#include <algorithm>
#include <cstdlib>

#include "scan/recognition_scan.hpp"

namespace headtrack::scan {

AllMaximaScan::AllMaximaScan(int w, int h, const kernels::Table& kernels) : scorer_(w, h, kernels) {}

const std::vector<FaceWindow>& AllMaximaScan::scan(const cv::Mat& image, const net::SomBank& detector,
                                                   double threshold_percent) {
  found_.clear();
  scorer_.check(image, detector, "detector-only scan");
  const cv::Rect c = scorer_.centres(image.size());
  if (c.empty() || detector.empty()) return found_;
  const int w = scorer_.width(), h = scorer_.height();
  const int xo = offset_x(w), yo = offset_y(h);
  const uint32_t threshold = net::sad_for_confidence(threshold_percent, detector.length());
  const int nx = (c.width - 1) / xo + 1, ny = (c.height - 1) / yo + 1;
  grid_.assign(static_cast<size_t>(nx) * static_cast<size_t>(ny), UINT32_MAX);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      grid_[static_cast<size_t>(j) * nx + i] =
          scorer_.score(image, {c.x + i * xo, c.y + j * yo}, detector).sad;
  maxima_.clear();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const uint32_t s = grid_[static_cast<size_t>(j) * nx + i];
      if (s > threshold) continue;
      bool top = true;
      for (int dj = -1; dj <= 1 && top; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if ((di == 0 && dj == 0) || ii < 0 || jj < 0 || ii >= nx || jj >= ny) continue;
          if (grid_[static_cast<size_t>(jj) * nx + ii] < s) {
            top = false;
            break;
          }
        }
      }
      if (top) maxima_.push_back({{c.x + i * xo, c.y + j * yo}, s, 0});
    }
  }
  for (FaceWindow& m : maxima_) {
    for (int y = std::max(c.y, m.centre.y - yo); y <= std::min(c.y + c.height - 1, m.centre.y + yo); ++y) {
      for (int x = std::max(c.x, m.centre.x - xo); x <= std::min(c.x + c.width - 1, m.centre.x + xo); ++x) {
        if (x == m.centre.x && y == m.centre.y) continue;
        const kernels::Winner win = scorer_.score_below(image, {x, y}, detector, m.sad);
        if (win.sad < m.sad) {
          m.sad = win.sad;
          m.centre = {x, y};
        }
      }
    }
    m.confidence = detector.confidence(m.sad);
  }
  std::stable_sort(maxima_.begin(), maxima_.end(),
                   [](const FaceWindow& a, const FaceWindow& b) { return a.sad < b.sad; });
  for (const FaceWindow& m : maxima_) {
    const bool near_better = std::any_of(found_.begin(), found_.end(), [&](const FaceWindow& k) {
      return std::abs(k.centre.x - m.centre.x) * 2 < w && std::abs(k.centre.y - m.centre.y) * 2 < h;
    });
    if (!near_better) found_.push_back(m);
  }
  return found_;
}

}  // namespace headtrack::scan
