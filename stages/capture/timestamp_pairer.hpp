// Pairs left and right frames of two free-running cameras by camera timestamp. Plain logic over
// opaque handles (the Aravis source passes its buffers), so it is tested without cameras.
//
// Frames of one side arrive in timestamp order. A left and a right frame pair when their timestamps
// differ by at most max_skew_ns. A frame that can no longer pair (the other side has already moved
// past it) is dropped as kUnpaired; when several pairs are ready, take() returns the newest and drops
// the older ones as kStale (live capture never queues stale frames). A side may hold at most
// `max_pending` frames waiting for a partner; beyond that its oldest is dropped as kUnpaired.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "base/vocabulary.hpp"
#include "capture/capture_types.hpp"

namespace headtrack::capture {

using headtrack::Side;

struct StampedFrame {
  int64_t timestamp_ns = 0;
  uintptr_t handle = 0;  // the caller's buffer
};

struct DroppedFrame {
  Side side = Side::kLeft;
  StampedFrame frame;
  FrameDrop reason = FrameDrop::kUnpaired;
};

struct FramePair {
  StampedFrame left;
  StampedFrame right;
};

class TimestampPairer {
 public:
  TimestampPairer(int64_t max_skew_ns, size_t max_pending);

  // Adds a frame of one side. Frames (of each side) must come in non-decreasing timestamp order; one
  // that goes back in time is dropped as kUnpaired (appended to `dropped`).
  void push(Side side, StampedFrame frame, std::vector<DroppedFrame>& dropped);
  // The newest pair ready, if any; frames that can no longer pair go to `dropped`.
  std::optional<FramePair> take(std::vector<DroppedFrame>& dropped);
  // Empties one side (its camera was lost), every frame dropped with `reason`.
  void clear(Side side, FrameDrop reason, std::vector<DroppedFrame>& dropped);
  size_t pending(Side side) const { return queue(side).size(); }
  // For frames pushed from now on and those waiting (the cameras' rate changed: half the new period).
  void set_max_skew(int64_t max_skew_ns) { max_skew_ns_ = max_skew_ns; }
  int64_t max_skew() const { return max_skew_ns_; }

 private:
  std::deque<StampedFrame>& queue(Side s) { return queues_[static_cast<size_t>(s)]; }
  const std::deque<StampedFrame>& queue(Side s) const { return queues_[static_cast<size_t>(s)]; }

  int64_t max_skew_ns_;
  size_t max_pending_;
  std::array<std::deque<StampedFrame>, 2> queues_;
};

}  // namespace headtrack::capture
