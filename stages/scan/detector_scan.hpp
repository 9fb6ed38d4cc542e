// The detector-only mode of thesis 5.3.3: the tracker's detector network (trained on many people, see
// net::continue_som) run over whole frames, every local maximum over the threshold marked as a face
// ("modifying the algorithm Scanning ... to search for all local maxima"). On one image:
//   1. the detector at every x_offset, y_offset (w/10, h/10) from (w/2, h/2), the grid of the scans;
//   2. every grid centre at or under the threshold whose SAD no 8-neighbour of the grid beats is a local
//      maximum of the confidence; each is searched pixel by pixel within +-x_offset, +-y_offset (the
//      tracker's refinement, with the detector network), keeping its best window (the first on ties);
//   3. refined windows whose centres lie within half a face of a better one's are dropped.
// Faces larger than the window are found on the smaller levels of a pyramid, one scan per level; the
// caller merges the levels.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"
#include "scan/window_scorer.hpp"

namespace headtrack::scan {

struct FaceWindow {
  cv::Point centre;  // window centre in the scanned image's pixels
  uint32_t sad = UINT32_MAX;
  double confidence = 100.0;  // thesis percent, 0 % perfect
};

class AllMaximaScan {
 public:
  AllMaximaScan(int w, int h, const kernels::Table& kernels = kernels::active());

  // `image` CV_8UC1, `detector` of the scan's face size. Best (lowest SAD) first.
  const std::vector<FaceWindow>& scan(const cv::Mat& image, const net::SomBank& detector,
                                      double threshold_percent);
  uint64_t evaluations() const { return scorer_.evaluations(); }

 private:
  WindowScorer scorer_;
  std::vector<uint32_t> grid_;
  std::vector<FaceWindow> maxima_, found_;
};

}  // namespace headtrack::scan
