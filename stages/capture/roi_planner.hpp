// Region-of-interest feedback (thesis 7.2, "area-scan"): while the tracker holds the face, both
// cameras read only a window around where the face will be, plus a margin; when the face is lost
// they read the full frame again. Plain logic, no cameras and no threads: the graph's region-feedback
// edge (engine/flow/region_feedback.hpp) runs it after each frame's output and hands the changes to
// the cameras' reading thread.
//
// Geometry. The tracker reports the face window (centre, size) in the rectified level-0 image of
// the side it tracks. The next frames' search covers the detector's 2w x 2h area around the
// predicted centre plus half a window (thesis 5.2 (8)), so a frame needs the face centre +- 1.5 w,
// 1.5 h. The prediction is linear (next = current + velocity) and looks `lead_frames` ahead: the
// frames already in flight when a region is set were read with the old one. The other camera needs
// the same rows (the stereo match runs along rows) and the same window shifted by every disparity the
// match may try: around the face's disparity (+- disparity_margin, plus its predicted change) when
// it is known, else the tracker's whole depth range. Those rectangles are mapped back to raw camera pixels
// (the rectifier's maps; identity for an ideal rig) and both cameras get the same vertical extent.
//
// Keeping and moving regions. A region is kept while what the next frames need stays inside it. When
// the need leaves it but still fits in its size, the region MOVES: same width and height, new offsets,
// placed around the need (centred, inside the frame). A camera can take a move while it streams
// (OffsetX/OffsetY), whereas a new size stops and restarts its acquisition (about 100 ms without frames
// on Aravis's fake cameras), so the size is set anew (needed area + margin) only when the need no longer
// fits in it (the face grew, the disparity range widened), or when the region has become much larger than
// a new one would be (RoiPlannerOptions::max_area_ratio: the face shrank, the disparity became known).
// Both cameras keep the same rows throughout.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

namespace headtrack::capture {

// Where the tracker found the face in one frame.
struct FaceObservation {
  bool located = false;
  bool left_tracked = true;  // the side whose image `centre` is in
  cv::Point2d centre{0, 0};  // rectified level-0 pixels of that image
  cv::Size window;           // the face window at level 0
  double disparity = 0;      // left x - right x of the face (its stereo match); 0: unknown
};

// The two cameras' regions, in raw full-frame pixels.
struct StereoRegions {
  cv::Rect left, right;
  bool operator==(const StereoRegions&) const = default;
};

// Maps a rectangle of rectified pixels to the bounding box of the raw pixels it samples.
class RectifiedToRaw {
 public:
  RectifiedToRaw() = default;  // the identity (an ideal rig: the front end does not rectify)
  // map_x, map_y: cv::remap's maps from rectified to raw pixels, in either of OpenCV's forms (two
  // CV_32FC1 maps, or the fixed-point CV_16SC2 + CV_16UC1 pair of cv::initUndistortRectifyMap).
  RectifiedToRaw(const cv::Mat& map_x, const cv::Mat& map_y);

  cv::Rect map(const cv::Rect& rectified, cv::Size raw) const;

 private:
  cv::Mat x_, y_;  // CV_32FC1, empty: identity
};

struct RoiPlannerOptions {
  cv::Size frame;            // each camera's full frame
  int margin_px = 32;        // added around the needed area when a region is set
  int lead_frames = 5;       // how far ahead the prediction looks (frames in flight + 1)
  double min_disparity = 0;  // the tracker's disparity range (left x - right x, pixels)
  double max_disparity = 64;
  double disparity_margin = 16;  // around a known disparity (the tracker searches +-8 while tracking)
  // A held region is set anew, smaller, once its area exceeds this many times the area a new region
  // (needed area + margin) would have, on either camera (>= 1; a larger ratio: fewer restarts, larger
  // readouts).
  double max_area_ratio = 2.0;
};

class RoiPlanner {
 public:
  RoiPlanner(const RoiPlannerOptions& options, RectifiedToRaw left = {}, RectifiedToRaw right = {});

  // The regions the cameras should read after this frame's observation.
  StereoRegions update(const FaceObservation& face);
  StereoRegions full_frame() const;

 private:
  // What the next frames need of each camera, raw pixels, same rows on both.
  StereoRegions needed(const FaceObservation& face, cv::Point2d velocity, double disparity_velocity) const;

  RoiPlannerOptions options_;
  RectifiedToRaw left_, right_;
  StereoRegions current_;
  std::optional<FaceObservation> previous_;  // the last located observation of the same side
};

// What the cameras should be told, frame after frame: the planner's regions, as changes (nothing
// while they stay the same), counted. The cameras start at the full frame.
class RegionRequests {
 public:
  explicit RegionRequests(const RoiPlanner& planner) : planner_(planner), wanted_(planner_.full_frame()) {}

  // The regions to apply after this observation, or nullopt when they stay as they were.
  std::optional<StereoRegions> observe(const FaceObservation& face);

  struct Stats {
    int64_t changes = 0;             // region changes handed to the cameras
    int64_t full_frame_returns = 0;  // of those, back to the full frame
    int64_t moves = 0;               // of those, both regions the same sizes as before, at new places
  };
  const Stats& stats() const { return stats_; }

 private:
  RoiPlanner planner_;
  StereoRegions wanted_;
  Stats stats_;
};

}  // namespace headtrack::capture
