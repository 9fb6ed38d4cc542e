// The training driver of thesis 5.2.2 for one camera: from the first frame's ellipse it follows the
// user's face through the training recording and collects one face vector per frame (the "training
// NN" of 512), from which net::train_recognizer and net::train_som build the three banks.
//
// First frame: the elliptical head tracker refines the given centre (step 1.3). The thesis searches
// +-w/2, +-h/2; we search +-w/10, +-h/10 by default (first_search): the user's ellipse is trusted to a
// tenth, and on the simulator's video person the wider search let the gradient lock onto the jaw and
// collar, 16 px below the face, which then biased every tracked position;
// from then on the centre's y stays fixed (step 1.4: chin-down poses and necklines pull the ellipse
// down). Every later frame (step 2):
//   - incremental: the window centre in [x - w/2, x + w/2] on row y closest by SAD to the training
//     net so far (ties: the one nearest the previous x);
//   - elliptical: the head tracker's best centre in the same range, smoothed (step 1.5, 2.3);
//   - if the incremental x drifts more than w/10 from the smoothed elliptical x, the elliptical one
//     is taken (step 2.3); the window there is appended to the training net.
// The smoothing of the elliptical positions is the thesis's: the median of the last four. On a face
// moving fast (2 px a frame) that median lags about 3 px, close to w/10, and can "correct" a training
// net that was right (tests/train measures up to w/8 on such a face). Smoothing the offset between the
// two estimates instead removes the lag but, on the simulator's video person, whose outline the head
// tracker reads with a bias of its own, it corrected every other frame and the banks came out poor:
// measured, and dropped.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"
#include "scan/window_scorer.hpp"
#include "train/elliptical_head_tracker.hpp"

namespace headtrack::train {

struct TrainingStep {
  cv::Point centre;        // where the face vector of this frame was taken
  cv::Point incremental;   // the training net's choice
  cv::Point elliptical;    // the smoothed elliptical head tracker's choice
  bool corrected = false;  // the elliptical choice replaced the incremental one
  double confidence = 0;   // of the incremental match, thesis percent (0 for the first frame)
};

class TrainingCollector {
 public:
  // `first`: the ellipse on the first frame, as centre and face size (w, h >= 8).
  // first_search: the refinement range of the first frame, in tenths of the face size (5: the thesis).
  TrainingCollector(cv::Point first_centre, cv::Size face, size_t frames = 512,
                    const kernels::Table& kernels = kernels::active(), int first_search = 1);

  // Feeds the next frame (CV_8UC1, all of one size); returns what was done. Throws
  // std::invalid_argument when the face window no longer fits in the image, or when more than
  // `frames` frames are fed.
  const TrainingStep& add(const cv::Mat& frame);

  bool full() const { return training_.count() >= capacity_; }
  const net::SomBank& training_set() const { return training_; }
  const std::vector<TrainingStep>& steps() const { return steps_; }
  cv::Size face() const { return face_; }

 private:
  cv::Point clamp_to_image(cv::Point c, cv::Size size) const;
  int smoothed_elliptical_x(int x);

  cv::Size face_;
  size_t capacity_;
  scan::WindowScorer scorer_;
  EllipticalHeadTracker ellipse_;
  net::SomBank training_;
  std::vector<uint8_t> window_;
  std::vector<TrainingStep> steps_;
  std::vector<int> recent_x_;  // the last four elliptical x, for the median
  cv::Point centre_;
  int first_search_;
};

}  // namespace headtrack::train
