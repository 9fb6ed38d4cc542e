#include "engine/flow/region_feedback.hpp"

#include <utility>

namespace headtrack::engine::flow {

capture::FaceObservation face_observation(const track::Pose& p) {
  capture::FaceObservation f;
  f.located = p.located && p.side != Side::kNone;
  f.left_tracked = p.side != Side::kRight;
  f.centre = p.centre;
  f.window = p.window;
  f.disparity = p.valid ? p.disparity : 0;
  return f;
}

void RegionFeedback::observe(const track::Pose& pose) {
  observe(face_observation(pose));
}

void RegionFeedback::observe(const capture::FaceObservation& face) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto change = requests_.observe(face)) pending_ = *change;
}

std::optional<capture::StereoRegions> RegionFeedback::take() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(pending_, std::nullopt);
}

capture::RegionRequests::Stats RegionFeedback::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requests_.stats();
}

}  // namespace headtrack::engine::flow
