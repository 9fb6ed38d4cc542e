// A tap on the session's frames (SessionDescription::tap): something that looks at the frames as they go
// by without holding them up, such as the live view (engine/view). The session calls it in the output
// stage, after the outputs, on the thread that runs the output (serial, in frame order), and from the
// head of the graph for each frame dropped there. It must not block and should cost a few microseconds:
// a tap that wants a frame's images copies them, at most once per display period, and hands them to
// a thread of its own; it never keeps a reference to the frame past the call (the slot is reused).
#pragma once

#include "engine/core/latency_record.hpp"

namespace headtrack::engine::flow {

struct FrameWork;  // bodies.hpp

class FrameTap {
 public:
  virtual ~FrameTap() = default;
  // Every frame that went through, in frame order; `last`: the input's last frame (a recording).
  virtual void on_frame(const FrameWork& w, bool last) noexcept = 0;
  // Every pair as it is read, before the head of the graph admits or drops it (w holds its raw images
  // and its record up to the capture stage's end); the reading thread, in frame order. It must cost no
  // more than a few microseconds: the next pair waits. Default: nothing.
  virtual void on_read(const FrameWork& /*w*/) noexcept {}
  // A frame dropped at the head of the graph (live), with its reason; the reading thread.
  virtual void on_drop(DropReason reason) noexcept = 0;
  // The run ended (after the last on_frame).
  virtual void on_end() noexcept = 0;
};

}  // namespace headtrack::engine::flow
