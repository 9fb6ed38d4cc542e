#include "scan/window_search.hpp"

#include "scan/recognition_scan.hpp"

namespace headtrack::scan {

WindowSearch::WindowSearch(int w, int h, const kernels::Table& kernels) : scorer_(w, h, kernels) {}

SearchResult WindowSearch::search(const cv::Mat& image, cv::Point predicted, const net::SomBank& detector,
                                  const net::SomBank& tracker, double detection_threshold_percent) {
  scorer_.check(image, detector, "window search (detector)");
  scorer_.check(image, tracker, "window search (tracker)");
  SearchResult r;
  const cv::Rect valid = scorer_.centres(image.size());
  if (valid.empty() || detector.empty() || tracker.empty()) return r;
  const int w = scorer_.width();
  const int h = scorer_.height();
  const int xo = offset_x(w);
  const int yo = offset_y(h);
  const int kx = (w / 2) / xo;
  const int ky = (h / 2) / yo;

  // 1. Detector grid: the best centre, the first in raster order among equal SADs. The prediction's
  // own centre is scored first, so its SAD bounds the others from the start (the face is usually near
  // it): a centre before the best in raster order wins a tie, so it is scored under best + 1, one
  // after it under best. The same centre and SAD as scoring every centre in full, in raster order.
  scorer_.reset_evaluations();
  kernels::Winner best;
  const auto before = [](cv::Point a, cv::Point b) { return a.y != b.y ? a.y < b.y : a.x < b.x; };
  if (valid.contains(predicted)) {
    best = scorer_.score(image, predicted, detector);
    r.detected = predicted;
  }
  for (int j = -ky; j <= ky; ++j) {
    for (int i = -kx; i <= kx; ++i) {
      const cv::Point p{predicted.x + i * xo, predicted.y + j * yo};
      if (!valid.contains(p) || p == predicted) continue;
      const bool wins_tie = r.detected.x < 0 || before(p, r.detected);
      const uint32_t bound = best.sad == UINT32_MAX ? UINT32_MAX : best.sad + (wins_tie ? 1 : 0);
      const kernels::Winner win = scorer_.score_below(image, p, detector, bound);
      if (win.index == UINT32_MAX) continue;
      best = win;
      r.detected = p;
    }
  }
  r.detector_evaluations = scorer_.evaluations();
  if (r.detected.x < 0) return r;
  r.detector_sad = best.sad;
  r.detector_confidence = net::confidence_percent(best.sad, scorer_.length());
  r.found = best.sad <= net::sad_for_confidence(detection_threshold_percent, scorer_.length());
  if (!r.found) return r;

  // 2. Tracker refinement, the detector's best first.
  scorer_.reset_evaluations();
  kernels::Winner tbest = scorer_.score(image, r.detected, tracker);
  r.position = r.detected;
  for (int dy = -yo; dy <= yo; ++dy) {
    for (int dx = -xo; dx <= xo; ++dx) {
      const cv::Point q{r.detected.x + dx, r.detected.y + dy};
      if ((dx == 0 && dy == 0) || !valid.contains(q)) continue;
      const kernels::Winner win = scorer_.score_below(image, q, tracker, tbest.sad);  // only a better one
      if (win.index != UINT32_MAX) {
        tbest = win;
        r.position = q;
      }
    }
  }
  r.tracker_evaluations = scorer_.evaluations();
  r.tracker_sad = tbest.sad;
  r.tracker_confidence = net::confidence_percent(tbest.sad, scorer_.length());
  return r;
}

cv::Rect WindowSearch::read_area(cv::Point predicted) const {
  const int w = scorer_.width(), h = scorer_.height();
  const int xo = offset_x(w), yo = offset_y(h);
  const int rx = ((w / 2) / xo) * xo + xo, ry = ((h / 2) / yo) * yo + yo;  // centres' reach
  // The window of centre c spans [c - w/2, c - w/2 + w).
  return {predicted.x - rx - w / 2, predicted.y - ry - h / 2, 2 * rx + w, 2 * ry + h};
}

}  // namespace headtrack::scan
