// Live stereo capture through Aravis (GigE Vision, USB3 Vision) as an io::FrameSource.
//
//   aravis:LEFT,RIGHT   two cameras, each named by IPv4 address, device id or serial number
//   aravis-sbs:CAM      one camera whose frames hold left | right side by side
//
// Each camera is set to Mono8, its full frame, a fixed frame rate, a fixed exposure and a fixed gain
// with automatic exposure and gain off (thesis 4.2.2), and checked back; a camera that is missing or
// refuses any of it fails the constructor with an io::InputError naming the camera. Free-running
// cameras are paired by camera timestamp within CaptureOptions::max_skew_ns; with
// TriggerMode::kSoftware each read triggers both cameras and pairs the answers.
//
// Buffers: each camera's stream owns a pool of Aravis buffers sized for the full frame; Aravis's
// stream thread fills them and nothing else runs on it (no callback is installed). All calls on a
// live camera, pops and pushes happen on the thread that calls read()/poll()/set_roi(): the object is
// not thread-safe, except request_stop(). Two helper threads only wait on Aravis calls that block for
// seconds when a camera is gone (opening an address nobody answers; closing a dead camera), each on
// objects no other thread holds, so read() keeps its pace while a camera is away.
//
// Faults: a buffer whose status is not success (lost packets, ...) is counted and given back, never
// returned; frames that cannot pair are counted by reason (CaptureStats). A camera that goes silent
// for lost_after_ms, or whose control channel is lost, is counted as disconnected, closed, and looked
// for again every reconnect_every_ms from inside poll(); when it answers it is configured as before
// (the same region of interest included) and pairing resumes, without a restart.
//
// Region of interest (thesis 7.2): set_roi() makes one camera read only a window; frames keep the
// full-frame size and coordinates, the window's pixels at their place and 0 elsewhere, and
// last_pair() says which window each half holds. With set_region_feedback(), the regions a
// RegionSource hands over (the tracker's face window, planned by capture/roi_planner.hpp) are applied to both
// cameras at the start of each read, on the reading thread.
//
// Moves and restarts: a change that only moves a camera's region (the same width and height, new
// offsets) is written while the camera streams (OffsetX/OffsetY, after checking that they are writable
// now: GenICam features may be locked during acquisition), so no frame is lost; both cameras' offsets
// are written one after the other, and frames already in flight keep the region they were read with.
// Any other change (a new size, the full frame) stops the camera, sets the region and starts it again
// (the first frame after a start is dropped, and Aravis's fake camera sends nothing for about 100 ms). A
// camera that refuses a move (locked or read-only offsets, a write refused or not taken) is said so once
// (CaptureOptions::log) and from then on changes its regions with a restart. CaptureStats counts the
// moves (region_moves) and the restarts.
//
// Frame rate with a region (CaptureOptions::roi_fps): a change of region size stops the cameras it
// concerns, sets their regions, reads each camera's frame-rate upper bound at its new region (a real
// camera raises it as the readout shrinks), sets both cameras to min(roi_fps, both bounds) while either
// reads a window, or back to CaptureOptions::fps when both read the full frame, and starts them again.
// Both cameras always run at one rate (the pairing tolerance follows it: half its period), each change
// is logged once (CaptureOptions::log) and counted in CaptureStats::rates. A move keeps the sizes, so it
// keeps the rate (a camera's bound follows its readout size, not where the window lies).
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "capture/aravis/region_policy.hpp"
#include "capture/capture_types.hpp"
#include "capture/live_source.hpp"
#include "capture/roi_planner.hpp"
#include "capture/timestamp_pairer.hpp"

namespace headtrack::capture {

struct AravisCamera;  // camera.hpp
class Janitor;        // janitor.hpp

// Its code, by concern: aravis_source.cpp (opening, reading and pairing, delivery, the software
// trigger), camera.cpp (one camera's GenICam set-up, region, rate, closing), buffer_lending.cpp (full
// frames lent to the graph, regions copied), reconnection.cpp (lost cameras found again), regions.cpp
// (applying regions and rates) on region_policy.hpp (the plain rules), janitor.hpp (its helper threads).
class AravisSource final : public LiveSource {
 public:
  AravisSource(const CameraSpec& spec, const CaptureOptions& options);
  ~AravisSource() override;

  cv::Size size() const override;  // one camera's full frame (side by side: half the camera's width)
  double fps() const override;     // the rate the cameras were set to (as they report it)
  std::string describe() const override;

  // Blocks until a good pair arrives (frame ids 0, 1, 2, ... over the pairs returned), or returns
  // false once request_stop() was called. Cameras that are lost meanwhile are reconnected.
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override;

  // As read(), but gives up after timeout_ms (so a caller can report a lost camera while waiting).
  PollResult poll(cv::Mat& left, cv::Mat& right, io::FrameInfo& info, int timeout_ms) override;
  // Thread-safe: makes read() return false (checked at least every few milliseconds).
  void request_stop() override { stop_.store(true); }

  const CapturedPairInfo& last_pair() const override { return last_pair_; }
  CaptureStats stats() const override;

  // Region of interest of one camera, in full-frame pixels; applied while streaming (a move of the
  // present region's size written during acquisition, any other change with acquisition stopped and
  // started again around it). Throws io::InputError if it does not lie inside the frame, or for a
  // side-by-side camera. The camera may widen it to its size increments.
  void set_roi(Side side, const cv::Rect& roi);
  // Both cameras' regions in one change (moves first, on both; each camera stopped at most once; the
  // frame rate follows a change of size).
  void set_rois(const cv::Rect& left, const cv::Rect& right);
  void clear_roi(Side side) { set_roi(side, cv::Rect({0, 0}, size())); }
  cv::Rect roi(Side side) const;
  // The rate both cameras were last set to (CaptureOptions::fps, or the region rate while a region is
  // held and CaptureOptions::roi_fps is set).
  double current_fps() const override;
  // Two cameras (not a side-by-side one).
  bool supports_regions() const override { return spec_.layout == CameraSpec::Layout::kPair; }
  // Borrowed, may be nullptr (no feedback); it must outlive the reads. Not for side-by-side cameras.
  void set_region_feedback(RegionSource* feedback) override;

 private:
  PollResult poll_until(cv::Mat& left, cv::Mat& right, io::FrameInfo& info, int64_t deadline_ns);
  void service_connections(int64_t now_ns);
  void drain(AravisCamera& cam, Side side, int64_t now_ns);
  void take_buffer(AravisCamera& cam, Side side, void* buffer, int64_t now_ns);
  void give_back(const std::vector<DroppedFrame>& dropped);
  void mark_lost(Side side, const std::string& why);
  void wait_for_frames(int64_t deadline_ns);
  bool deliver_pair(const FramePair& pair, cv::Mat& left, cv::Mat& right, io::FrameInfo& info);
  // One half of a pair into `out`: lent (a full frame, `lent` true: the caller keeps the buffer out of
  // its stream) or copied. False if the buffer does not fit the frame.
  bool take_pixels(void* buffer, AravisCamera& camera, cv::Mat& out, cv::Rect& region, bool& lent);
  bool deliver_side_by_side(void* buffer, cv::Mat& left, cv::Mat& right, io::FrameInfo& info);
  void trigger_if_due(int64_t now_ns);
  void count_drop(FrameDrop reason, int64_t n = 1);
  void apply_regions(const cv::Rect (&wanted)[2]);
  void refuse_moves(int camera, const std::string& why);
  void set_rate(bool (&stopped)[2]);
  void restart(bool (&stopped)[2]);
  void note_setting();
  int n_cameras() const;

  CameraSpec spec_;
  CaptureOptions options_;
  cv::Size frame_size_;  // one camera's full frame
  double fps_ = 0;
  std::unique_ptr<Janitor> reaper_;  // closes dead cameras (their Aravis calls wait for timeouts)
  std::unique_ptr<Janitor> prober_;  // looks for lost cameras
  std::unique_ptr<AravisCamera> cams_[2];
  TimestampPairer pairer_;
  std::vector<DroppedFrame> dropped_;  // scratch, reused
  CaptureStats stats_;
  CapturedPairInfo last_pair_;
  int64_t next_frame_id_ = 0;
  int64_t last_trigger_ns_ = 0;
  bool trigger_outstanding_ = false;
  int64_t last_poll_end_ns_ = 0;
  RegionSource* feedback_ = nullptr;
  std::optional<RateBook> rates_;  // the rates and regions the cameras ran at (set once they are open)
  void* newest_sbs_ = nullptr;     // side by side: the newest good frame (an ArvBuffer) not yet returned
  std::atomic<bool> stop_{false};
};

// Opens "aravis:LEFT,RIGHT" or "aravis-sbs:CAM" (the spellings above) with `options`. The backend
// registry (capture/backend.hpp) opens these inputs for everyone else; tests of this backend call it.
std::unique_ptr<AravisSource> open_aravis(const std::string& spec, const CaptureOptions& options = {});

}  // namespace headtrack::capture
