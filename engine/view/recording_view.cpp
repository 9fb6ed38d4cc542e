#include "engine/view/recording_view.hpp"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include "io/frame_source.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::engine::view {

namespace {

constexpr size_t kCached = 64;  // encoded frames kept

}  // namespace

RecordingView::RecordingView(const RecordingViewOptions& options) : options_(options) {
  namespace fs = std::filesystem;
  meta_ = io::read_meta(options_.recording);
  SceneInfo scene;
  scene.mode = "review";
  scene.source = "recording:" + options_.recording.string();
  scene.image = meta_.size;
  scene.fps = meta_.fps;
  scene.frames = meta_.frame_count;
  if (track::find_calibration(options_.recording.string(), options_.calib)) {
    rig_.emplace(track::open_rig(options_.recording.string(), meta_.size, options_.calib, options_.shading));
    const SceneInfo r = scene_info(*rig_, options_.tracker, {}, meta_.size);
    scene.focal_px = r.focal_px;
    scene.cx = r.cx;
    scene.cy = r.cy;
    scene.baseline_mm = r.baseline_mm;
  } else if (options_.shading) {
    throw io::InputError(
        options_.recording.string() +
        ": a shading calibration needs the stereo calibration too (no calib.yml; pass --calib)");
  }
  scene.min_depth_mm = options_.tracker.min_depth_mm;
  scene.max_depth_mm = options_.tracker.max_depth_mm;
  scene.recognition_threshold = options_.tracker.recognition_threshold;
  scene.detection_threshold = options_.tracker.detection_threshold;
  if (options_.truth) {
    const fs::path t = options_.recording / "truth.csv";
    if (!fs::exists(t))
      throw io::InputError(t.string() +
                           ": --truth: the recording has no truth.csv (the simulator writes it)");
    truth_ = eval::read_truth_csv(t);
    scene.truth = true;
    if (!rig_) {
      scene.focal_px = truth_->rig.focal_px;
      scene.cx = truth_->rig.cx;
      scene.cy = truth_->rig.cy;
      scene.baseline_mm = truth_->rig.baseline_mm;
    }
  }
  poses_.resize(static_cast<size_t>(meta_.frame_count));
  if (options_.poses) {
    scene.poses = true;
    const auto poses = track::read_pose_csv(*options_.poses);
    for (const auto& p : poses) {
      if (p.frame_id < 0 || p.frame_id >= meta_.frame_count)
        throw io::InputError(fmt::format("{}: frame {} is not a frame of {} ({} frames)",
                                         options_.poses->string(), p.frame_id, options_.recording.string(),
                                         meta_.frame_count));
      poses_[static_cast<size_t>(p.frame_id)] = p;
      if (p.window.area() > 0) scene.face = p.window;
    }
  }
  info_ = view::info_json(scene);
}

RecordingView::~RecordingView() = default;

std::string RecordingView::info_json() {
  return info_;
}

RecordingView::Shown RecordingView::shown(int64_t frame) {
  std::lock_guard lock(mutex_);
  if (auto it = cache_.find(frame); it != cache_.end()) return it->second;
  Shown e;
  const std::string name = io::frame_file_name(frame, meta_.frame_format);
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const auto file = options_.recording / (side == Side::kLeft ? "left" : "right") / name;
    cv::Mat raw = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (raw.empty() || raw.size() != meta_.size)
      continue;  // not served (404); the recording is checked by track
    cv::Mat shown = raw;
    track::ImagePyramid pyramid;
    if (rig_) {
      (side == Side::kLeft ? rig_->left : rig_->right)->process(raw, pyramid);
      shown = pyramid.level[0];
    }
    (side == Side::kLeft ? e.left : e.right) = std::make_shared<const cv::Mat>(shown.clone());
  }
  cache_[frame] = e;
  order_.push_back(frame);
  while (order_.size() > kCached) {
    cache_.erase(order_.front());
    order_.pop_front();
  }
  return e;
}

std::shared_ptr<const std::string> RecordingView::image(Side side, int64_t frame, ImageFormat format) {
  if (frame < 0 || frame >= meta_.frame_count) return nullptr;
  const Shown e = shown(frame);
  const auto& image = side == Side::kLeft ? e.left : e.right;
  return image ? encode_image(*image, format, options_.jpeg_quality) : nullptr;
}

std::optional<std::string> RecordingView::state_json(int64_t frame) {
  if (frame < 0) frame = 0;
  if (frame >= meta_.frame_count) return std::nullopt;
  const auto at = [&](int64_t f) -> const track::Pose* {
    if (f < 0 || !poses_[static_cast<size_t>(f)]) return nullptr;
    return &*poses_[static_cast<size_t>(f)];
  };
  track::Pose none;
  none.frame_id = frame;
  const track::Pose* p = at(frame);
  const track::Pose& pose = p != nullptr ? *p : none;
  const Windows w = windows_of(pose, at(frame - 1), at(frame - 2));
  // The trail: the poses file's positions of the last seconds of the recording.
  const auto back = static_cast<int64_t>(options_.history_s * (meta_.fps > 0 ? meta_.fps : 30));
  std::string trail;
  for (int64_t f = std::max<int64_t>(0, frame - back); f <= frame; ++f)
    if (const auto* q = at(f); q != nullptr && q->valid)
      trail += fmt::format("{}[{:.1f},{:.1f},{:.1f}]", trail.empty() ? "" : ",", q->smoothed_mm.x,
                           q->smoothed_mm.y, q->smoothed_mm.z);
  std::string truth;
  if (truth_) {
    const eval::TruthRow* t = truth_->target(frame);
    if (t != nullptr && (t->visible_left || t->visible_right)) {
      const auto rect = [&](cv::Point2d c, bool visible) {
        return visible ? fmt::format("[{:.1f},{:.1f},{:.1f},{:.1f}]", c.x - t->face_w / 2,
                                     c.y - t->face_h / 2, t->face_w, t->face_h)
                       : std::string("null");
      };
      truth = fmt::format(",\"truth_boxes\":[{},{}],\"truth_position\":[{:.1f},{:.1f},{:.1f}]",
                          rect(t->left, t->visible_left), rect(t->right, t->visible_right), t->position_mm.x,
                          t->position_mm.y, t->position_mm.z);
    } else {
      truth = ",\"truth_boxes\":null,\"truth_position\":null";
    }
  }
  return fmt::format("{{{},\"has_pose\":{},\"trail\":[{}]{}}}", pose_json_members(pose, w), p != nullptr,
                     trail, truth);
}

}  // namespace headtrack::engine::view
