// The training driver of thesis 5.2.2 for one camera: from the first frame's ellipse it follows the
// user's face through the training recording and collects one face vector per frame (the "training
// NN" of 512), from which net::train_recognizer and net::train_som build the three banks.
//
// First frame (step 1.3): the user's centre is the reference. The elliptical head tracker refines it
// (+-w/10, +-h/10 by default, first_search; the thesis searches +-w/2, +-h/2), but only to learn how far
// its outline sits from the user's centre (offset_); the windows are taken at the user's centre and every
// later elliptical estimate is shifted back by that offset. Taking the windows at the refined centre
// instead put them (-3.3, +5.5) px off the simulator's exact dummy face centre (the head tracker's
// 44x50 ellipse fitted edges inside the dummy's 1.35x larger mask).
// Every later frame (step 2):
//   - incremental: the window centre in [x - w/2, x + w/2] on row y closest by SAD to the anchor
//     (the first `anchor_frames` windows of the training net), then in [y - h/10, y + h/10] at that x
//     (ties: the one nearest the previous centre). The thesis matches against the whole training net so
//     far and keeps y fixed (step 1.4); measured on the simulator's dummy head over the teddy background
//     (tools: the training recording's truth), that drifted onto the static background (whose windows
//     then match themselves perfectly) by up to 48 px in x, and the fixed y left the windows up to 18 px
//     off while the head swayed +-25 mm; matched against the first window and searched in y as well,
//     the windows stayed within 1 px of the dummy's face centre (3-5 px on the video person, whose
//     truth is itself a silhouette estimate);
//   - elliptical: the head tracker's best centre in [x - w/2, x + w/2], smoothed (step 1.5, 2.3) by the
//     thesis's median of the last four;
//   - the elliptical x is taken (step 2.3) only when it is more than w/10 from the incremental x AND the
//     incremental match is poor (confidence worse than correction_confidence, the net has lost the
//     face): on a textured background the head tracker's outline locks onto background edges while the
//     net's match is still good, and its "corrections" moved the windows 8-45 px off the face;
//   - the window there is appended to the training net.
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

struct CollectorParams {
  // The incremental search matches against the first `anchor_frames` windows of the training net.
  size_t anchor_frames = 1;
  // The head tracker's x replaces the net's only when the net's match is worse than this (percent).
  double correction_confidence = 10.0;
};

class TrainingCollector {
 public:
  // `first`: the ellipse on the first frame, as centre and face size (w, h >= 8).
  // first_search: the refinement range of the first frame, in tenths of the face size (5: the thesis).
  TrainingCollector(cv::Point first_centre, cv::Size face, size_t frames = 512,
                    const kernels::Table& kernels = kernels::active(), int first_search = 1,
                    const CollectorParams& params = {});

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
  net::SomBank anchor_{face_.width, face_.height};  // the first params_.anchor_frames windows
  std::vector<uint8_t> window_;
  std::vector<TrainingStep> steps_;
  std::vector<int> recent_x_;  // the last four elliptical x, for the median
  cv::Point centre_;
  cv::Point offset_{0, 0};  // the user's first centre minus the head tracker's refinement of it
  int first_search_;
  CollectorParams params_;
};

}  // namespace headtrack::train
