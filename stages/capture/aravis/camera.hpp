// One Aravis camera: opening it by address, id or serial number, its GenICam set-up (Mono8, full frame,
// fixed rate, exposure and gain, automatic control off: thesis 4.2.2), its stream and buffers, its region
// of interest and frame rate while it runs, and closing it (off the reading thread when it may be dead).
// Internal to capture/aravis/; AravisSource drives two of these (or one side-by-side camera) from its
// reading thread, which alone calls into them (Aravis objects are not thread-safe).
#pragma once

#include <arv.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "capture/aravis/buffer_lending.hpp"
#include "capture/aravis/janitor.hpp"
#include "capture/aravis/region_policy.hpp"
#include "capture/capture_types.hpp"

namespace headtrack::capture {

// The answer of a background attempt to open a lost camera.
struct ProbeSlot {
  std::mutex mutex;
  bool in_flight = false;
  ArvCamera* camera = nullptr;  // opened, not yet configured; handed to the reading thread
  std::string open_id;
  std::string address;
  std::string error;
};

struct AravisCamera {
  std::string name;     // as given
  std::string open_id;  // what arv_camera_new gets
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  int stream_fd = -1;          // a GigE Vision stream's socket (Aravis's; guarded: stream_guard.hpp), or -1
  int64_t refused_before = 0;  // packets its earlier streams' guards refused (stream_fd's drops)
  std::shared_ptr<Lending> lending;  // the stream's buffers lent to the graph (see Lending)
  gulong lost_handler = 0;
  std::atomic<bool> control_lost{false};
  int skip_frames = 0;                  // frames still to drop as kStartup after acquisition (re)started
  std::atomic<int> stream_priority{0};  // the stream thread's SCHED_FIFO priority; < 0: it was refused
  int64_t last_buffer_ns = 0;           // last buffer popped (or start of streaming)
  int64_t last_attempt_ns = 0;          // last attempt to (re)open
  cv::Rect roi;                         // wanted region, empty: full frame
  RegionIncrements increments;          // the steps of its offsets and sizes
  // Region moves (same size, new offsets) are written while it streams until it refuses one; then
  // they stop and restart it like any other change (kept across reconnects: the same camera).
  bool moves_while_streaming = true;
  double rate = 0;        // the frame rate it said it runs at, the last time it was set
  double asked_rate = 0;  // the frame rate last asked of it
  cv::Size full;          // full frame of the camera as it reports it
  CameraStats* stats = nullptr;
  Janitor* reaper = nullptr;  // closes a dead camera's objects off the reading thread
  std::shared_ptr<ProbeSlot> probe = std::make_shared<ProbeSlot>();

  bool connected() const { return stream != nullptr; }

  // Opens the camera by name: resolve, arv_camera_new (both may wait seconds if it is not there).
  static ArvCamera* open_by_name(const std::string& name, std::string& open_id, std::string& address);
  void open(const CaptureOptions& o);
  // Configures and starts a camera just opened; on failure closes it and throws CameraError.
  void adopt(ArvCamera* opened, const CaptureOptions& o);
  void configure(const CaptureOptions& o);
  // A GigE Vision stream: finds its socket and guards it (stream_guard.hpp) before acquisition starts.
  void guard_stream(size_t payload);
  // Packets the guards of its streams refused so far (not from the camera, malformed, or no room).
  int64_t refused_packets() const;
  // Sets the region (widened to the camera's increments) and remembers what the camera took.
  void set_region(const cv::Rect& wanted);
  // Where its present region would move to hold `wanted` (region_policy.hpp's move_target); nullopt
  // also when it takes no moves while streaming.
  std::optional<cv::Point> move_target(const cv::Rect& wanted) const;
  // Checks that the offsets a move to `to` changes can be written now, while it streams (MoveRefused).
  void check_move(cv::Point to) const;
  // Writes one offset while it streams (the frames it fills from then on carry it).
  void write_offset(const char* feature, int value);
  // After write_offset: reads the offsets back; the region is then the present one at `to`.
  void finish_move(cv::Point to);
  // The highest frame rate it accepts with its present region.
  double rate_upper_bound() const;
  // Sets the frame rate (acquisition stopped) and remembers what it took.
  void set_rate(double fps);
  // Closes the stream (freeing its buffers) and the camera. `alive`: also stop acquisition first (a
  // dead camera would only make that wait for its timeouts); a camera that may be dead is handed to
  // the reaper, in that order: stream, then camera.
  void close(bool alive);
};

}  // namespace headtrack::capture
