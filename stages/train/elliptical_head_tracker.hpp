// The elliptical head tracker used during training (thesis 5.2.2, refs [37, 38]), of the kind of
// Birchfield's (CVPR 1998): a candidate centre is scored by the intensity gradient along the perimeter
// of the face ellipse, projected on the ellipse's normal,
//   score(c) = 1/N * sum_i |n_i . g(c + p_i)|,
// and the best-scoring centre within the search range is kept. The ellipse is the one inscribed in the
// trained w x h face window. The gradient (3x3 Sobel) is computed only where the scores need it: a
// training search reads a few thousand pixels of a frame, not all of them.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace headtrack::train {

class EllipticalHeadTracker {
 public:
  // w, h: the face window; `samples` perimeter points (evenly spaced in angle).
  EllipticalHeadTracker(int w, int h, int samples = 96);

  // Takes a new frame (CV_8UC1; copied, so the caller may reuse its buffer). Allocates only when the
  // frame size changes.
  void set_frame(const cv::Mat& frame);

  // The score of the ellipse centred at `centre`; perimeter points outside the image count as 0.
  double score(cv::Point centre) const;

  // The best centre in [centre.x - rx, centre.x + rx] x [centre.y - ry, centre.y + ry], scanning every
  // pixel; ties go to the candidate closest to `centre` (then the first in raster order).
  cv::Point search(cv::Point centre, int rx, int ry) const;

 private:
  struct Sample {
    cv::Point offset;  // perimeter point relative to the centre, rounded to a pixel
    float nx, ny;      // unit outward normal there
  };
  // Makes the gradient valid at every perimeter point of the ellipses centred in `centres`.
  void cover(const cv::Rect& centres) const;
  double score_covered(cv::Point centre) const;

  std::vector<Sample> samples_;
  cv::Rect reach_;  // bounding box of the sample offsets
  cv::Mat frame_;
  // The frame's gradient (CV_16S), valid inside computed_ only. Filled lazily by the const scoring
  // calls (a cache: the results are those of a whole-frame Sobel).
  mutable cv::Mat gx_, gy_;
  mutable cv::Rect computed_;
};

}  // namespace headtrack::train
