// Recognition apart from the frames (issue 13 item 5): in a live run of the graph, a frame that needs
// recognition does not hold the frames behind it. The graph runner (the tracker node) calls track() for
// every frame, in frame order:
//   - a frame in RECOGNIZE mode, or one that loses the track, goes out at once, not located (as an
//     unlocked frame does today), and its levels are copied here for a recognition of its own, which
//     the runner starts beside the frames (run(), on a thread of its own; at most one at a time);
//   - every frame that reaches the tracker while that recognition runs goes out at once, not located,
//     with the log mode `pending` (engine/core/latency_record.hpp);
//   - the first frame after the recognition ends adopts its lock (Tracker::adopt: its predicted window
//     from the lock's position, as the frame after a recognition frame is tracked in process()) and is
//     tracked from it; when recognition found nothing, or the face is not at the lock on this frame,
//     the next recognition starts on this frame.
// Nothing here runs a thread: the runner decides where run() runs. Replay and the serial runner never
// use it, so their poses stay those of Tracker::process, bit for bit.
#pragma once

#include <atomic>
#include <cstdint>

#include "engine/flow/bodies.hpp"
#include "track/front_end.hpp"
#include "track/tracker.hpp"

namespace headtrack::engine::flow {

class DeferredRecognition {
 public:
  // Turns the tracker's deferral on (Tracker::set_defer_recognition) until destroyed. Throws
  // std::invalid_argument for a tracker with several tracks.
  explicit DeferredRecognition(track::Tracker& tracker);
  ~DeferredRecognition();
  DeferredRecognition(const DeferredRecognition&) = delete;
  DeferredRecognition& operator=(const DeferredRecognition&) = delete;

  // The tracker's part of frame w (stamped as the tracker stage), on the tracker node's thread in frame
  // order. True: a recognition of this frame is to start; the caller has run() called once, on any
  // thread, before it calls track() again or not (the next frames go out pending until it ends).
  bool track(FrameWork& w);
  // The recognition track() asked for; the next track() after it returns adopts its result. The scans
  // run in order on the calling thread (its one core; the frames keep the others).
  void run();

  // Recognitions started, and frames that went out pending (while one ran).
  int64_t started() const { return started_; }
  int64_t pending() const { return pending_; }

 private:
  enum State : int { kIdle = 0, kRunning = 1, kReady = 2 };
  track::Tracker& tracker_;
  std::atomic<int> state_{kIdle};
  // The frame being recognized: a copy of its levels (its slot goes on to the next frames).
  track::ImagePyramid left_, right_;
  int64_t frame_id_ = -1;
  track::Tracker::Hint hint_;
  track::Tracker::Lock lock_;  // run()'s result
  int64_t started_ = 0, pending_ = 0;
};

}  // namespace headtrack::engine::flow
