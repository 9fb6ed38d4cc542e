#include "engine/flow/deferred_recognition.hpp"

namespace headtrack::engine::flow {

DeferredRecognition::DeferredRecognition(track::Tracker& tracker) : tracker_(tracker) {
  tracker_.set_defer_recognition(true);
}

DeferredRecognition::~DeferredRecognition() {
  tracker_.set_defer_recognition(false);
}

bool DeferredRecognition::track(FrameWork& w) {
  ScopedStage stage(w.record, Stage::tracker);
  const int state = state_.load(std::memory_order_acquire);
  if (state == kRunning) {
    // The tracker is not touched: its recognition may be reading its networks right now.
    w.pose = track::Pose{};
    w.pose.frame_id = w.info.frame_id;
    w.pose.mode = headtrack::Mode::kRecognize;
    w.record.mode = Mode::pending;
    ++pending_;
    return false;
  }
  if (state == kReady) {
    state_.store(kIdle, std::memory_order_relaxed);
    w.pose = tracker_.adopt(w.info.frame_id, lock_, w.left, w.right);
  } else {
    w.pose = tracker_.process(w.info.frame_id, w.left, w.right);  // deferred: never recognizes
  }
  w.record.mode = log_mode(w.pose.mode);
  if (tracker_.mode() == headtrack::Mode::kTrack) return false;
  // Recognition of this frame, on a copy of its levels (every pixel: a window-only frame that lost the
  // track computes the rest now, on this thread).
  w.left.require_all();
  w.right.require_all();
  for (int lv = 0; lv < track::kLevels; ++lv) {
    w.left.level[static_cast<size_t>(lv)].copyTo(left_.level[static_cast<size_t>(lv)]);
    w.right.level[static_cast<size_t>(lv)].copyTo(right_.level[static_cast<size_t>(lv)]);
  }
  frame_id_ = w.info.frame_id;
  hint_ = tracker_.recognition_hint();
  ++started_;
  state_.store(kRunning, std::memory_order_release);
  return true;
}

void DeferredRecognition::run() {
  lock_ = tracker_.recognize_lock(frame_id_, left_, right_, hint_);
  state_.store(kReady, std::memory_order_release);
}

}  // namespace headtrack::engine::flow
