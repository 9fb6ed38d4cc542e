// Detection and tracking in the predicted window (thesis 5.2 (4) second part, (8), (9)):
//   1. the detector at every x_offset, y_offset (w/10, h/10) over the 2w x 2h window centred on the
//      predicted position, less its w/2, h/2 borders, so every tested face window lies inside the
//      2w x 2h window: centres within +-w/2, +-h/2 of the prediction. We anchor that grid on the
//      prediction itself (offsets k * x_offset), so a face that did not move is tested exactly where
//      it was. Centres whose window leaves the image are skipped.
//   2. the tracker pixel by pixel within +-x_offset, +-y_offset of the detector's best; the detector's
//      best is scored first, so of equal tracker SADs the detector's position is kept.
// found is false when the detector's best is over the detection threshold (back to recognition) or
// when no centre of the window lies in the image.
//
// Each step after its first window (the prediction's centre, the detector's best) is split into
// kParts parts, row r of the step's windows (from the top) in part r mod kParts, each part scored
// under its own bound (from that first window's SAD on) by a scorer of its own, so a caller can run
// the parts on several threads (issue 19: a tracking frame is mostly this search). The parts are
// combined by SAD, then raster order, so the result is the one raster loop's above however the parts
// run; as each part's work depends only on its own rows, so do the evaluations counted. Eight parts:
// on two cores the faster thread takes more of them (bench/RESULTS.md, issue 19).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"
#include "scan/window_scorer.hpp"

namespace headtrack::scan {

struct SearchResult {
  bool found = false;
  cv::Point detected{-1, -1};  // the detector's best centre
  cv::Point position{-1, -1};  // after the tracker's refinement: the face position
  uint32_t detector_sad = UINT32_MAX;
  double detector_confidence = 100.0;
  uint32_t tracker_sad = UINT32_MAX;
  double tracker_confidence = 100.0;
  uint64_t detector_evaluations = 0;
  uint64_t tracker_evaluations = 0;
};

// Runs task(0) ... task(n - 1), in any order and on any threads, and returns when all are done (the
// tracker's TaskRunner). Empty: in order, on the caller's thread.
using PartRunner = std::function<void(int n, const std::function<void(int)>& task)>;

class WindowSearch {
 public:
  static constexpr int kParts = 8;

  WindowSearch(int w, int h, const kernels::Table& kernels = kernels::active());

  // `image` CV_8UC1; both banks of the search's face size; threshold in the thesis's percent. `run`
  // runs the parts of each step (see above); `image` and the banks are only read meanwhile.
  SearchResult search(const cv::Mat& image, cv::Point predicted, const net::SomBank& detector,
                      const net::SomBank& tracker, double detection_threshold_percent,
                      const PartRunner& run = {});
  // Every pixel search() can read for this prediction (not clipped to the image): the detector's
  // windows at centres within +-w/2, +-h/2 and the tracker's within +-w/10, +-h/10 of those.
  cv::Rect read_area(cv::Point predicted) const;

 private:
  struct Best {
    uint32_t sad = UINT32_MAX;
    cv::Point at{-1, -1};  // none yet
  };
  void run_parts(const PartRunner& run, const std::function<void(int)>& part);

  std::array<WindowScorer, kParts> scorers_;
  std::array<Best, kParts> parts_;
};

}  // namespace headtrack::scan
