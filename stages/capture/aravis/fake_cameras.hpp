// GigE Vision fake cameras (Aravis's ArvGvFakeCamera) serving frames from memory, so the capture
// source, the tracker or any Aravis viewer can be pointed at a recording as if it were two cameras.
//
// Each camera listens on one IPv4 address (GVCP port 3956: two cameras need two addresses, which on
// one machine means a network namespace with 127.0.0.2 on lo, scripts/netns). Its sensor is the
// frames' size, Mono8; a client may set a region of interest, the frame rate, exposure and gain as on
// a real camera.
//
// Which frame a camera sends: free-running, time is cut into slots of the camera's present frame period
// (CLOCK_REALTIME, the clock Aravis's fake camera uses); the frame sent in the slot that starts at t
// carries the timestamp t and is frame (t / recording period) mod N of the loop, the recording period
// being 1 / FakeCameraOptions::fps (the recording's own rate) whatever rate the client set. So the
// recording plays in world time: a client that raises the rate samples the same world more often
// (recording frames repeat), and a timestamp always names a recording frame (t / recording period).
// Two cameras, even in two processes, send the same frame with the same timestamp in the same slot, and
// a client that pairs them by timestamp gets matching halves. With TriggerMode=On (software trigger)
// the frame of the n-th trigger moment is frame n of the loop, stamped when it is sent: cameras that
// share FakeCameraOptions::trigger_moments (those of one process) and answer a trigger within one
// recording period of each other answer with the same moment (capture/aravis/trigger_moments.hpp); a camera
// without one counts its own triggers.
//
// Frame rate range: Aravis's fake camera describes AcquisitionFramePeriod as 1000 us to 10 s, i.e.
// 0.1 to 1000 fps, fixed: it does not model a sensor readout limit, so a smaller region of interest
// does not raise its upper bound (as a real camera's would); it only means fewer packets per frame.
// FakeCameraOptions::line_time_us adds a simple one to the description clients read: the shortest
// period becomes max(1000 us, Height x line time), so the upper bound rises as the region's height
// shrinks. (The camera's own pacing follows whatever period a client sets.)
//
// Region moves: Aravis's fake camera reads OffsetX/OffsetY (and Width/Height) each time it fills a frame,
// and its thread answers control packets between frames, so offsets a client writes while it streams
// apply from the next frame it fills, whose leader carries them. Width and Height must not change while
// it streams (its frame buffer is sized at the start of acquisition). FakeCameraOptions::
// offsets_locked_while_streaming describes the offsets as locked during acquisition instead.
#pragma once

#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/aravis/trigger_moments.hpp"
#include "io/frame_source.hpp"

namespace headtrack::capture {

struct FakeCameraOptions {
  // The recording's frame rate: which frame a timestamp names, and the camera's rate until a client
  // sets one (at most 1000).
  double fps = 200;
  double lost_packet_ratio = 0;  // fraction of stream packets (leader, data, trailer) not sent, 0..1
  int realtime_priority = 0;   // > 0: the camera's thread runs SCHED_FIFO at this priority (steadier pacing)
  bool without_mono8 = false;  // describe a camera without Mono8 (a fault for tests: clients must refuse it)
  // > 0: describe a readout limit, the shortest frame period max(1000 us, Height x this) (0 to 10000 us)
  int line_time_us = 0;
  // Describe OffsetX and OffsetY as locked while the camera acquires (pIsLocked on its acquisition flag),
  // as some real cameras do: a client must stop acquisition to move its region of interest.
  bool offsets_locked_while_streaming = false;
  // Software trigger: the moments the cameras given this object share (null: each counts its own).
  std::shared_ptr<TriggerMoments> trigger_moments;
  // Live content instead of the loop's frames (the loop's first frame then only gives the sensor size):
  // called on the camera's thread for every frame it sends, as it fills the frame, with the frame's
  // timestamp (CLOCK_REALTIME ns); it draws the whole sensor image (CV_8UC1, the loop's size) into
  // `frame`. It must not block: it is the scene in front of the camera (e.g. a square that follows a
  // latency probe's flips after a delay), sampled when the frame is taken. Empty: the loop.
  std::function<void(int64_t stamp_ns, cv::Mat& frame)> content;
};

// Trigger moments for cameras serving a recording at `fps` (FakeCameraOptions::fps): frames they fill
// within one recording period of each other image one moment. Give the same one to both cameras.
std::shared_ptr<TriggerMoments> shared_trigger_moments(double fps);

// The frames a camera serves, in memory: every frame of one side of a recording, looped.
using FrameLoop = std::shared_ptr<const std::vector<cv::Mat>>;

// Reads every frame of `source` (at most max_frames, > 0) into a left and a right loop. Throws
// io::InputError if it has none or the frames are not 8-bit gray.
void load_frame_loops(io::FrameSource& source, int64_t max_frames, FrameLoop& left, FrameLoop& right);

class FakeCamera {
 public:
  // Starts serving at once. Throws io::InputError naming the address if the camera cannot start
  // (address not on this machine or taken by another camera), or on bad options.
  FakeCamera(FrameLoop frames, const std::string& address, const std::string& serial,
             const FakeCameraOptions& options);
  ~FakeCamera();
  FakeCamera(const FakeCamera&) = delete;
  FakeCamera& operator=(const FakeCamera&) = delete;

  const std::string& address() const;
  const std::string& serial() const;
  cv::Size size() const;
  // Frames handed to the network so far (a client's acquisition running).
  int64_t frames_sent() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace headtrack::capture
