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
  uint64_t moment(const void* camera, int64_t time_ns) { return take(camera, time_ns).index; }

  // The moment and its timestamp: every frame of one moment carries the same one (the cameras of a rig
  // triggered together stamp one exposure), and a new moment's is at least window_ns after the last
  // one's, as a sensor of that frame period cannot begin exposures closer together (the fake camera
  // waits until then before it sends). So frames of two moments never lie within half a period of each
  // other, where the client's timestamp pairing would match them. Stamped at fill time, frames of
  // adjacent moments (a late answer beside the next moment's early one) fell that close and were paired:
  // the software-trigger test failed so 3 times in 42 runs here (load about 25), each pair one moment
  // apart.
  struct Moment {
    uint64_t index = 0;
    int64_t stamp_ns = 0;
  };
  Moment take(const void* camera, int64_t time_ns);

 private:
  std::mutex mutex_;
  const int64_t window_ns_;
  bool started_ = false;
  uint64_t current_ = 0;
  int64_t began_ns_ = 0;
  int64_t stamp_ns_ = 0;            // the current moment's timestamp
  std::vector<const void*> taken_;  // the cameras with a frame of the current moment
};

}  // namespace headtrack::capture
