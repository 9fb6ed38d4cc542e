// What the page is told, as JSON, for the live view and the recording view alike: the scene that does
// not change (image size, the rig's shared view, the thresholds) and one frame's pose with the windows
// to draw (the face window and its ellipse on the tracked side, its stereo partner in the other image,
// the predicted search window while tracking).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "engine/view/server.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"

namespace headtrack::engine::view {

struct SceneInfo {
  std::string mode = "live";  // "live" (a tracking session) or "review" (headtrack view RECORDING)
  std::string source;         // the input's description
  std::string user;
  cv::Size image;  // level 0 of both cameras
  cv::Size face;   // the trained face window
  // The rectified cameras: focal length and principal point (pixels), baseline (mm), for the top and
  // side views' fields of view; the tracker's depth range.
  double focal_px = 0, cx = 0, cy = 0, baseline_mm = 0;
  double min_depth_mm = 0, max_depth_mm = 0;
  double recognition_threshold = 0, detection_threshold = 0;
  bool cameras = false;  // live cameras (not a file)
  double fps = 0;        // the input's rate
  int64_t frames = -1;   // the recording's length (review; live: -1)
  bool truth = false;    // review: the simulator's truth is drawn
  bool poses = false;    // review: a poses file is drawn
};

SceneInfo scene_info(const track::Rig& rig, const track::TrackerConfig& config, cv::Size face,
                     cv::Size image);
std::string info_json(const SceneInfo& s);

// The windows drawn for one frame, in level-0 pixels of the image they belong to.
struct Windows {
  std::optional<cv::Rect2d> face;     // the tracked side's face window (ellipse inscribed)
  std::optional<cv::Rect2d> partner;  // its stereo partner in the other image (same rows, - disparity)
  std::optional<cv::Rect2d> search;   // TRACK: the detector's 2w x 2h window around the prediction
};
// `previous`, `before`: the two frames' poses before this one (the prediction next = c + (c - p),
// thesis 5.2 (10), at level 0; the tracker predicts at its level, so this may differ by a pixel).
Windows windows_of(const track::Pose& p, const track::Pose* previous, const track::Pose* before);

// The pose's fields and windows as JSON members (no braces): "frame":..,"mode":..,...
std::string pose_json_members(const track::Pose& p, const Windows& w);

std::string json_string(const std::string& s);  // quoted, escaped

// An 8-bit image as JPEG bytes (null when it cannot be encoded, or is empty).
std::shared_ptr<const std::string> encode_jpeg(const cv::Mat& image, int quality);
// An 8-bit image as BMP bytes (null when it cannot be encoded, or is empty).
std::shared_ptr<const std::string> encode_bmp(const cv::Mat& image);
// `image` in `format` (quality: the JPEG's).
std::shared_ptr<const std::string> encode_image(const cv::Mat& image, ImageFormat format, int quality);

}  // namespace headtrack::engine::view
