// Which moment a software-triggered fake camera images. Cameras of a stereo rig that are triggered
// together expose the same instant, so two fake cameras that share a TriggerMoments (the cameras of one
// `headtrack fake-cameras` process) and fill a triggered frame within `window_ns` of each other get the
// same moment, and send the same frame of their recordings. A camera whose partner did not answer (its
// trigger lost, or answered late) starts a moment of its own, and the next trigger that reaches both
// brings them together again: what one missed or did twice never shifts the two sequences apart (as a
// count of triggers per camera did, once the client triggered again after a late answer).
// Plain logic, thread-safe (each fake camera fills frames on its own thread).
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

namespace headtrack::capture {

class TriggerMoments {
 public:
  // window_ns > 0: how far apart two cameras' frames of one trigger may be filled.
  explicit TriggerMoments(int64_t window_ns);

  // The moment (0, 1, 2, ...) of the frame that `camera` (any id unique per camera) fills at time_ns
  // (non-decreasing per camera). The current moment if it began at most window_ns before and this
  // camera has no frame of it yet; otherwise a new one, begun now.
  uint64_t moment(const void* camera, int64_t time_ns);

 private:
  std::mutex mutex_;
  const int64_t window_ns_;
  bool started_ = false;
  uint64_t current_ = 0;
  int64_t began_ns_ = 0;
  std::vector<const void*> taken_;  // the cameras with a frame of the current moment
};

}  // namespace headtrack::capture
