// Synthetic truth and poses for the eval tests.
#pragma once

#include <map>

#include "eval/truth.hpp"

namespace headtrack::eval::testing {

inline RigInfo test_rig() {
  RigInfo r;
  r.width = 320;
  r.height = 240;
  r.focal_px = 500;
  r.cx = 159.5;
  r.cy = 119.5;
  r.baseline_mm = 300;
  return r;
}

// A target row (person 1) at `mm`, its face box 40x40 at (100,100) left and (80,100) right.
inline TruthRow target_row(int64_t frame, cv::Point3d mm, bool visible = true) {
  TruthRow r;
  r.frame = frame;
  r.time_s = static_cast<double>(frame) / 30.0;
  r.person = 1;
  r.name = "target";
  r.visible = r.visible_left = r.visible_right = visible;
  r.position_mm = mm;
  r.left = {100, 100};
  r.right = {80, 100};
  r.face_w = r.face_h = 40;
  r.fraction_left = r.fraction_right = visible ? 1.0 : 0.0;
  return r;
}

inline track::Pose pose(int64_t frame, bool located, cv::Point3d smoothed = {}, bool valid = false) {
  track::Pose p;
  p.frame_id = frame;
  p.located = located;
  p.valid = valid;
  p.side = located ? track::Side::kLeft : track::Side::kNone;
  p.centre = located ? cv::Point2d(100, 100) : cv::Point2d(-1, -1);
  p.window = {40, 40};
  p.smoothed_mm = p.raw_mm = smoothed;
  return p;
}

// Labels given per frame: the label every pixel of both images has.
class FrameLabels : public LabelLookup {
 public:
  std::map<int64_t, int> by_frame;
  int label(int64_t frame, track::Side, cv::Point) override { return by_frame.at(frame); }
};

}  // namespace headtrack::eval::testing
