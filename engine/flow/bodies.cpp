#include "engine/flow/bodies.hpp"

#include <algorithm>
#include <chrono>

#include "engine/core/threading.hpp"
#include "engine/flow/frame_tap.hpp"
#include "engine/flow/region_feedback.hpp"

namespace headtrack::engine::flow {

bool capture(io::FrameSource& source, FrameWork& w) {
  w.record.clear();
  w.info.arrival_steady_ns = 0;
  const int64_t start = steady_now_ns();
  if (!source.read(w.raw_left, w.raw_right, w.info)) return false;
  const int64_t end = steady_now_ns();
  w.record.frame_id = w.info.frame_id;
  w.record.camera_ns = w.info.left_timestamp_ns;
  if (w.info.arrival_steady_ns > 0) {
    // A live pair: the wait for it (idle, not latency) apart from its way from arrival to the graph; a
    // pair that arrived before read() was called waited in the source, which counts as capture.
    const int64_t arrival = std::min(w.info.arrival_steady_ns, end);
    w.record.arrival_ns = arrival;
    w.record.stamp_start(Stage::wait, start);
    w.record.stamp_end(Stage::wait, std::max(start, arrival));
    w.record.stamp_start(Stage::capture, arrival);
  } else {
    w.record.arrival_ns = end;
    w.record.stamp_start(Stage::capture, start);
  }
  w.record.stamp_end(Stage::capture, end);
  return true;
}

void front_end(track::CameraFrontEnd& fe, bool left, FrameWork& w, const track::LevelAreas* areas) {
  const cv::Mat& raw = left ? w.raw_left : w.raw_right;
  cv::Mat& scratch = left ? w.shaded_left : w.shaded_right;
  track::ImagePyramid& out = left ? w.left : w.right;
  const cv::Mat* shaded = nullptr;
  if (areas != nullptr) {
    const track::CameraFrontEnd::WindowWork work = fe.areas_for(*areas);
    {
      ScopedStage s(w.record, left ? Stage::shading_l : Stage::shading_r);
      shaded = &fe.shade_areas(raw, scratch, work);
    }
    {
      ScopedStage s(w.record, left ? Stage::rectify_l : Stage::rectify_r);
      fe.rectify_areas(*shaded, out, work);
    }
    ScopedStage s(w.record, left ? Stage::pyramid_l : Stage::pyramid_r);
    fe.reduce_areas(out, work);
    fe.attach(out, raw, scratch, work);
    return;
  }
  {
    ScopedStage s(w.record, left ? Stage::shading_l : Stage::shading_r);
    shaded = &fe.shade(raw, scratch);
  }
  {
    ScopedStage s(w.record, left ? Stage::rectify_l : Stage::rectify_r);
    fe.rectify(*shaded, out);
  }
  ScopedStage s(w.record, left ? Stage::pyramid_l : Stage::pyramid_r);
  fe.reduce(out);
}

void track_frame(track::Tracker& tracker, FrameWork& w) {
  ScopedStage s(w.record, Stage::tracker);
  if (tracker.max_users() == 1) {
    w.pose = tracker.process(w.info.frame_id, w.left, w.right);
  } else {
    tracker.process(w.info.frame_id, w.left, w.right, w.more_poses);
    w.pose = w.more_poses.front();
    w.more_poses.erase(w.more_poses.begin());
  }
  w.record.mode = log_mode(w.pose.mode);
}

void predict(prediction::PosePredictor& predictor, const io::FrameInfo& info, track::Pose& pose) {
  std::optional<cv::Point3d> raw, smoothed;
  if (pose.valid) {
    raw = pose.raw_mm;
    smoothed = pose.smoothed_mm;
  }
  const auto ahead = predictor.push(static_cast<double>(info.left_timestamp_ns) * 1e-9, raw, smoothed);
  pose.predicted = ahead.has_value();
  if (ahead) pose.predicted_mm = *ahead;
}

// The face window's distance from the nearest edge of the images, in face widths: the tracked image and,
// with a stereo match, the other one (the same rows, shifted by the disparity). -1 when not located.
float edge_distance(const track::Pose& p, cv::Size image) {
  if (!p.located || p.window.width <= 0) return -1;
  const double half_w = p.window.width / 2.0, half_h = p.window.height / 2.0;
  // disparity = left x - right x
  double left_x = p.centre.x, right_x = p.centre.x;
  if (p.valid && p.side == headtrack::Side::kRight)
    left_x += p.disparity;
  else if (p.valid)
    right_x -= p.disparity;
  const double d =
      std::min({std::min(left_x, right_x) - half_w, p.centre.y - half_h,
                image.width - (std::max(left_x, right_x) + half_w), image.height - (p.centre.y + half_h)});
  return static_cast<float>(std::max(0.0, d) / p.window.width);
}

namespace {

// The headtrack packet of one track's pose in frame w.
output::HeadtrackPacket packet_of(const Outputs& out, const FrameWork& w, const track::Pose& pose,
                                  headtrack::engine::Mode mode) {
  output::HeadtrackPacket p;
  p.frame_id = w.info.frame_id;
  p.camera_ns = w.info.left_timestamp_ns;
  p.mode = output::packet_mode(mode);
  p.side = output::wire_side(pose.side);
  p.valid = pose.valid;
  p.confidence = static_cast<float>(pose.confidence);
  p.raw_mm = {pose.raw_mm.x, pose.raw_mm.y, pose.raw_mm.z};
  p.smoothed_mm = {pose.smoothed_mm.x, pose.smoothed_mm.y, pose.smoothed_mm.z};
  if (pose.located && pose.user >= 0 && static_cast<size_t>(pose.user) < out.user_names.size()) {
    p.user = pose.user;
    p.user_name = out.user_names[static_cast<size_t>(pose.user)];
  }
  return p;
}

}  // namespace

void output(Outputs& out, FrameWork& w) {
  w.record.stamp_start(Stage::output);
  if (out.predictor != nullptr) predict(*out.predictor, w.info, w.pose);
  output::HeadtrackPacket p;
  if (out.udp != nullptr || out.dds != nullptr) p = packet_of(out, w, w.pose, w.record.mode);
  // With prediction on, the opentrack packet (what a display reads) carries the predicted position.
  std::optional<packet::Vec3> ahead;
  if (w.pose.predicted)
    ahead = packet::Vec3{w.pose.predicted_mm.x, w.pose.predicted_mm.y, w.pose.predicted_mm.z};
  w.record.output_ns = out.udp != nullptr ? out.udp->send(p, ahead) : steady_now_ns();
  // The other tracks: a headtrack packet each (the opentrack packet is the first track's).
  if (out.udp != nullptr)
    for (const track::Pose& more : w.more_poses)
      out.udp->send_headtrack(packet_of(out, w, more, log_mode(more.mode)));
  if (out.dds != nullptr) {
    out.dds->publish(p, edge_distance(w.pose, w.left.level[0].size()));
  }
  w.record.stamp_end(Stage::output);
  if (out.latency != nullptr) out.latency->submit(w.record);
  if (out.on_pose) out.on_pose(w);
}

void feed_back(Outputs& out, const FrameWork& w) {
  if (out.regions != nullptr) out.regions->observe(w.pose);
}

RunStats run_serial(io::FrameSource& source, track::Rig& rig, track::Tracker& tracker, Outputs& outputs,
                    int64_t max_frames) {
  use_engine_threads_only();
  RunStats stats;
  FrameWork w;
  const auto start = std::chrono::steady_clock::now();
  while ((max_frames < 0 || stats.frames < max_frames) && capture(source, w)) {
    if (outputs.tap != nullptr) outputs.tap->on_read(w);
    const auto plan = tracker.plan(w.info.frame_id);  // window-only while tracking
    front_end(*rig.left, true, w, plan ? &plan->left : nullptr);
    front_end(*rig.right, false, w, plan ? &plan->right : nullptr);
    track_frame(tracker, w);
    output(outputs, w);
    feed_back(outputs, w);
    ++stats.frames;
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (outputs.latency != nullptr) stats.latency_lost = outputs.latency->lost();
  return stats;
}

}  // namespace headtrack::engine::flow
