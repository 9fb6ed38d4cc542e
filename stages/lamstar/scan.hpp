// Detection with a LAMSTAR model over one image (one level of the 1/1.2 pyramid, thesis 6.9: "the input
// image is repeatedly sub-sampled by a factor of 1.2"). The image is resized to the model's internal
// scale once (model.hpp), then:
//   1. the grid: every window centre every w/10, h/10 from (w/2, h/2) (the detector's grid of thesis
//      5.2 (8); the thesis's LAMSTAR scanned every pixel, at 0.5 fps), each window pre-processed and
//      evaluated (network.hpp);
//   2. the grid's local maxima (no 8-neighbour with a larger margin) with a margin above the threshold,
//      best first: the best `refine` of them (or all of them, for the detector-only mode) are searched
//      pixel by pixel within +-w/10, +-h/10, keeping the best window of each (the first on ties);
//   3. refined windows closer than half a face to a better one are dropped.
// The scan owns its buffers (the resized image, the pre-processor's): one scan per image that is
// scanned at the same time as others.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "lamstar/model.hpp"

namespace headtrack::lamstar {

struct Hit {
  cv::Point centre;  // the face window's centre in the scanned image's pixels
  Output output;
};

struct ScanParams {
  std::optional<double> threshold;  // a window's margin must be above it (default: the model's)
  int refine = 4;                   // grid maxima refined pixel by pixel, best first (< 0: all of them)
};

class LevelScan {
 public:
  explicit LevelScan(const Model& model, const kernels::Table& kernels = kernels::active());

  // The faces found in `image` (CV_8UC1), best first. An image smaller than the face gives none.
  const std::vector<Hit>& scan(const cv::Mat& image, const ScanParams& params);
  // Evaluates the one window of centre `centre` (a valid centre of the image).
  Output evaluate(const cv::Mat& image, cv::Point centre);

  uint64_t evaluations() const { return evaluations_; }
  const Model& model() const { return *model_; }

 private:
  Output at(cv::Point centre, cv::Size image);

  const Model* model_;
  const kernels::Table* kernels_;
  Preprocessor pre_;
  std::vector<ModuleWinner> winners_;
  cv::Mat scaled_;
  std::vector<double> grid_;
  std::vector<Hit> candidates_, hits_;
  uint64_t evaluations_ = 0;
};

}  // namespace headtrack::lamstar
