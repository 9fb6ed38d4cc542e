// Live cameras as the engine and the apps see them, whatever the backend (capture/NAME/): a stereo
// FrameSource that runs until stopped, says what became of every frame, and may read regions of
// interest that the tracker feeds back. Backends implement it and register by input prefix
// (capture/backend.hpp); nothing outside a backend's folder names its class.
#pragma once

#include <cstdint>

#include "capture/capture_types.hpp"
#include "capture/roi_planner.hpp"
#include "io/frame_source.hpp"

namespace headtrack::capture {

// Where a backend takes the regions of interest its cameras should read: the engine's region-feedback
// edge (engine/flow/region_feedback.hpp) implements it. take() is called on the reading thread, once at
// the start of each read, and must not block.
class RegionSource {
 public:
  virtual ~RegionSource() = default;
  // The regions to apply now, once per change; nullopt when nothing changed since the last take().
  virtual std::optional<StereoRegions> take() = 0;
};

class LiveSource : public io::FrameSource {
 public:
  // Live cameras have no end: -1.
  int64_t frame_count() const final { return -1; }

  // read() blocks until a good pair arrives (frame ids 0, 1, 2, ... over the pairs returned), or
  // returns false once request_stop() was called. poll() gives up after timeout_ms instead, so a caller
  // can report a lost camera while it waits.
  enum class PollResult { kPair, kTimeout };
  virtual PollResult poll(cv::Mat& left, cv::Mat& right, io::FrameInfo& info, int timeout_ms) = 0;

  // Thread-safe and async-signal-safe (an atomic store): makes read() return false soon (within a
  // few milliseconds).
  virtual void request_stop() = 0;

  // What read() knows of the pair it just returned (regions, arrival times, camera frame counters).
  virtual const CapturedPairInfo& last_pair() const = 0;
  // Counters of every frame the cameras delivered, by what became of it.
  virtual CaptureStats stats() const = 0;
  // The rate the cameras run at now (the region rate while a region is held, CaptureOptions::roi_fps).
  virtual double current_fps() const = 0;

  // Whether set_region_feedback() can be used (two cameras that accept regions of interest).
  virtual bool supports_regions() const = 0;
  // Borrowed, may be nullptr (no feedback); it must outlive the reads. The regions it hands over are
  // applied at the start of each read, on the reading thread. Throws io::InputError naming the input
  // when !supports_regions().
  virtual void set_region_feedback(RegionSource* feedback) = 0;
};

}  // namespace headtrack::capture
