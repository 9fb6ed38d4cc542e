#include "scan/window_search.hpp"

#include <utility>

#include "scan/recognition_scan.hpp"

namespace headtrack::scan {

namespace {

template <size_t... I>
std::array<WindowScorer, sizeof...(I)> make_scorers(int w, int h, const kernels::Table& kernels,
                                                    std::index_sequence<I...>) {
  return {((void)I, WindowScorer(w, h, kernels))...};
}

}  // namespace

WindowSearch::WindowSearch(int w, int h, const kernels::Table& kernels)
    : scorers_(make_scorers(w, h, kernels, std::make_index_sequence<kParts>())) {}

void WindowSearch::run_parts(const PartRunner& run, const std::function<void(int)>& part) {
  if (run) {
    run(kParts, part);
  } else {
    for (int p = 0; p < kParts; ++p) part(p);
  }
}

SearchResult WindowSearch::search(const cv::Mat& image, cv::Point predicted, const net::SomBank& detector,
                                  const net::SomBank& tracker, double detection_threshold_percent,
                                  const PartRunner& run) {
  WindowScorer& first = scorers_[0];
  first.check(image, detector, "window search (detector)");
  first.check(image, tracker, "window search (tracker)");
  SearchResult r;
  const cv::Rect valid = first.centres(image.size());
  if (valid.empty() || detector.empty() || tracker.empty()) return r;
  const int w = first.width();
  const int h = first.height();
  const int xo = offset_x(w);
  const int yo = offset_y(h);
  const int kx = (w / 2) / xo;
  const int ky = (h / 2) / yo;
  const auto before = [](cv::Point a, cv::Point b) { return a.y != b.y ? a.y < b.y : a.x < b.x; };
  // a beats b: the lower SAD, of equal SADs the first in raster order.
  const auto beats = [&](const Best& a, const Best& b) {
    if (a.at.x < 0) return false;
    if (b.at.x < 0) return true;
    return a.sad != b.sad ? a.sad < b.sad : before(a.at, b.at);
  };
  // The best of the seed and the parts' bests (a part that found nothing better holds the seed).
  const auto best_of = [&](const Best& seed) {
    Best best = seed;
    for (const Best& b : parts_)
      if (beats(b, best)) best = b;
    return best;
  };
  const auto evaluations = [&] {
    uint64_t n = 0;
    for (WindowScorer& s : scorers_) n += s.evaluations();
    return n;
  };

  // 1. Detector grid: the best centre, the first in raster order among equal SADs. The prediction's
  // own centre is scored first, so its SAD bounds the others from the start (the face is usually near
  // it): a centre before the best in raster order wins a tie, so it is scored under best + 1, one
  // after it under best. Each part keeps the best of its rows and the prediction's centre; the best
  // of the parts is the centre and SAD of scoring every centre in full, in raster order.
  for (WindowScorer& s : scorers_) s.reset_evaluations();
  Best seed;
  if (valid.contains(predicted)) seed = {first.score(image, predicted, detector).sad, predicted};
  run_parts(run, [&](int part) {
    WindowScorer& scorer = scorers_[static_cast<size_t>(part)];
    Best best = seed;
    for (int j = -ky + part; j <= ky; j += kParts) {
      for (int i = -kx; i <= kx; ++i) {
        const cv::Point p{predicted.x + i * xo, predicted.y + j * yo};
        if (!valid.contains(p) || p == predicted) continue;
        const bool wins_tie = best.at.x < 0 || before(p, best.at);
        const uint32_t bound = best.sad == UINT32_MAX ? UINT32_MAX : best.sad + (wins_tie ? 1 : 0);
        const kernels::Winner win = scorer.score_below(image, p, detector, bound);
        if (win.index != UINT32_MAX) best = {win.sad, p};
      }
    }
    parts_[static_cast<size_t>(part)] = best;
  });
  const Best best = best_of(seed);
  r.detector_evaluations = evaluations();
  if (best.at.x < 0) return r;
  r.detected = best.at;
  r.detector_sad = best.sad;
  r.detector_confidence = net::confidence_percent(best.sad, first.length());
  r.found = best.sad <= net::sad_for_confidence(detection_threshold_percent, first.length());
  if (!r.found) return r;

  // 2. Tracker refinement, the detector's best first: another position only when strictly better, of
  // equal ones the first in raster order.
  for (WindowScorer& s : scorers_) s.reset_evaluations();
  const Best tseed{first.score(image, r.detected, tracker).sad, r.detected};
  run_parts(run, [&](int part) {
    WindowScorer& scorer = scorers_[static_cast<size_t>(part)];
    Best tbest = tseed;
    for (int dy = -yo + part; dy <= yo; dy += kParts) {
      for (int dx = -xo; dx <= xo; ++dx) {
        const cv::Point q{r.detected.x + dx, r.detected.y + dy};
        if ((dx == 0 && dy == 0) || !valid.contains(q)) continue;
        const kernels::Winner win = scorer.score_below(image, q, tracker, tbest.sad);  // only a better one
        if (win.index != UINT32_MAX) tbest = {win.sad, q};
      }
    }
    parts_[static_cast<size_t>(part)] = tbest;
  });
  // A part moves off the seed only for a lower SAD, so the seed is never beaten on a tie.
  const Best tbest = best_of(tseed);
  r.position = tbest.at;
  r.tracker_evaluations = evaluations();
  r.tracker_sad = tbest.sad;
  r.tracker_confidence = net::confidence_percent(tbest.sad, first.length());
  return r;
}

cv::Rect WindowSearch::read_area(cv::Point predicted) const {
  const int w = scorers_[0].width(), h = scorers_[0].height();
  const int xo = offset_x(w), yo = offset_y(h);
  const int rx = ((w / 2) / xo) * xo + xo, ry = ((h / 2) / yo) * yo + yo;  // centres' reach
  // The window of centre c spans [c - w/2, c - w/2 + w).
  return {predicted.x - rx - w / 2, predicted.y - ry - h / 2, 2 * rx + w, 2 * ry + h};
}

}  // namespace headtrack::scan
