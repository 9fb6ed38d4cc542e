// Live capture: how cameras are named on the command line, the settings a capture source applies to
// them, and the counters it keeps. Nothing here depends on Aravis (capture/aravis/ holds that code).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/frame_source.hpp"

namespace headtrack::capture {

// A camera input as written: NAME:LEFT,RIGHT (two cameras, each named by id, serial number or address
// as the backend NAME understands them) or NAME-sbs:CAM (one camera delivering left | right side by
// side, its width even). Parsed by capture/backend.hpp.
struct CameraSpec {
  enum class Layout { kPair, kSideBySide };
  std::string backend;  // NAME
  Layout layout = Layout::kPair;
  std::string left;   // the camera (kSideBySide: the one camera)
  std::string right;  // empty for kSideBySide
};

enum class TriggerMode {
  kFreeRunning,  // each camera runs at `fps`; left and right are paired by camera timestamp
  kSoftware,     // each read() triggers both cameras (TriggerSource=Software) and pairs the answers
};

struct CaptureOptions {
  double fps = 200;         // set on each camera and checked back (thesis 4.2.2: fixed, no auto)
  double exposure_us = 0;   // 0: half the frame period; always fixed, ExposureAuto off where present
  double gain = 0;          // fixed, GainAuto off where present
  int64_t max_skew_ns = 0;  // left/right camera timestamps further apart never pair; 0: half a period
  TriggerMode trigger = TriggerMode::kFreeRunning;
  // Aravis buffers per camera (pooled, sized for the full frame). Full frames are lent to the graph, so
  // up to its frames in flight + 2 of them are out of the stream at a time.
  int buffers = 16;
  int lost_after_ms = 500;       // a camera silent this long is counted as lost and reopened
  int reconnect_every_ms = 250;  // how often a lost camera is looked for again
  bool packet_resend = false;    // GigE packet resend requests (off: a frame with a hole is dropped)
  // > 0: each camera's Aravis stream thread (which receives the packets) runs SCHED_FIFO at this
  // priority, so a busy machine does not delay frames in the socket (needs root or CAP_SYS_NICE; a
  // refusal is reported in CameraStats::last_error, and the thread runs at normal priority).
  int realtime_priority = 0;
  // > 0: the frame rate while either camera reads a region of interest smaller than its frame (thesis
  // 7.2: a smaller readout, a higher rate). At each change of region both cameras are set to
  // min(roi_fps, each camera's frame-rate upper bound read after its region was set), the same rate on
  // both (pairing by timestamp needs it); back to `fps` when both read the full frame again. 0: `fps`
  // always. Free-running pairs only; refused (RegionRateError) if a camera cannot run that fast even at
  // its smallest region. With exposure_us 0 the exposure is then half the region rate's period, in both
  // modes (it stays fixed, so the images keep their brightness).
  double roi_fps = 0;
  // Where the source says what it did, one line each time (today: each change of frame rate, with the
  // rate asked and what each camera took). Called on the reading thread; empty: nothing is said.
  std::function<void(const std::string&)> log;
};

// CaptureOptions::roi_fps refused: negative, for cameras that cannot hold regions (side by side,
// software trigger), or outside the rates a camera accepts at its smallest region. The message names
// the camera and its range.
class RegionRateError : public io::InputError {
 public:
  using io::InputError::InputError;
};

// Why a frame taken from a camera was not returned as (half of) a good pair (the graph's drops at its
// head are engine::DropReason).
enum class FrameDrop {
  kIncomplete,   // the camera's buffer status was not success (lost packets, timeout, ...)
  kBadFormat,    // not Mono8, or a size that does not fit the frame
  kUnpaired,     // no frame of the other camera within max_skew_ns of its timestamp
  kStale,        // a newer pair was already waiting (live capture drops at the head)
  kPartnerLost,  // the other camera was disconnected
  // The first frame a camera sends after its acquisition (re)starts. Seen with two fake cameras under
  // load: that frame of the right camera sometimes held the left camera's image, whole, with a good
  // status (2 of ~60 runs of the capture tests at load 15); never a later frame.
  kStartup,
  kCount,
};
const char* frame_drop_name(FrameDrop reason);

struct CameraStats {
  std::string name;        // as given in the spec
  std::string address;     // where it was last found ("" before the first connection)
  bool connected = false;  // streaming now
  int64_t received = 0;    // buffers taken from the stream, good or not
  int64_t incomplete = 0;  // of those, with a buffer status other than success
  std::map<std::string, int64_t> incomplete_by_status;  // "missing_packets", "timeout", ...
  int64_t disconnects = 0;                              // times it was found lost
  // Those by cause: "no frame for N ms" (silent), "control channel lost", or "error" (opening,
  // configuring or streaming failed; last_error says the latest).
  std::map<std::string, int64_t> disconnects_by_cause;
  int64_t reconnects = 0;  // times it came back after being lost
  // Stream packets refused before they reached Aravis (capture/aravis/stream_guard.hpp): not from the
  // camera, malformed, or no room in the socket's buffer.
  int64_t refused_packets = 0;
  std::string last_error;  // the last failure to open or to stream, "" if none
};

struct CaptureStats {
  std::array<CameraStats, 2> cameras;  // left, right (side by side: only cameras[0] is used)
  int64_t paired = 0;                  // pairs returned by read()
  std::array<int64_t, static_cast<size_t>(FrameDrop::kCount)> dropped{};  // frames, by reason
  // Frames taken from the cameras that wait for a partner (neither paired nor dropped yet): received
  // by both cameras = 2 * paired + dropped_total() + waiting (side by side: paired + dropped + waiting).
  int64_t waiting = 0;
  int64_t region_changes = 0;  // regions of interest applied (each camera counts once)
  // Of those, moves applied while the camera streamed (the same width and height, new OffsetX/OffsetY
  // written during acquisition: no frame lost); the others stopped and restarted the camera.
  int64_t region_moves = 0;
  // Times a camera's acquisition was stopped and started again for a change of region or of frame rate
  // (each camera counts once; the first frame after each is dropped as kStartup). Reconnects not included.
  int64_t restarts = 0;
  int64_t windowed_pairs = 0;  // pairs returned with a half read through a region smaller than the frame
  // Halves handed over: lent (a full frame without padding: the Mat is a view of the camera's buffer,
  // which goes back to its stream when the last reference to the Mat is released) or copied (a region,
  // copied to its place in a full-frame image; a side-by-side frame's halves).
  int64_t lent = 0;
  int64_t copied = 0;
  // The frame rates the cameras were set to, in the order first set (the first: the full-frame rate
  // at the start), and the pairs read at each. A pair's rate is that of the newest setting whose
  // regions its two halves were read through (each buffer carries its region; a rate only changes
  // with the regions, CaptureOptions::roi_fps), so frames still in flight at a change count for the
  // setting they were read with.
  struct RateSetting {
    double asked = 0;               // the rate asked of both cameras
    std::array<double, 2> taken{};  // what each camera said it runs at (the last time it was set)
    int64_t times_set = 0;          // how often both cameras were set to it (the start included)
    int64_t pairs = 0;              // pairs returned whose halves were read at this rate
  };
  std::vector<RateSetting> rates;
  int64_t rate_changes = 0;  // changes of the cameras' rate after the start
  // Pairs whose halves' regions match no recent setting (a half matches the newest setting with its
  // region, else with its region's size: a frame filled between the two offset writes of a move), or
  // settings of two rates (read across a change).
  int64_t rate_unknown = 0;
  int64_t dropped_total() const;
  int64_t dropped_for(FrameDrop r) const { return dropped[static_cast<size_t>(r)]; }
};

// What read() knows about the pair it just returned, beyond io::FrameInfo.
struct CapturedPairInfo {
  // Where each camera's pixels lie in the full frame (the region of interest it was reading when it
  // took the frame). Pixels outside it are 0 in the frame read() returns.
  cv::Rect left_roi;
  cv::Rect right_roi;
  // Host arrival (the stream thread's system timestamp of the first packet, CLOCK_REALTIME ns; the
  // fake cameras' camera timestamps are CLOCK_REALTIME too).
  int64_t left_arrival_ns = 0;
  int64_t right_arrival_ns = 0;
  // Steady-clock time at which read() had both halves (the engine's clock).
  int64_t ready_steady_ns = 0;
  // The cameras' own frame counters.
  uint64_t left_camera_frame = 0;
  uint64_t right_camera_frame = 0;
};

}  // namespace headtrack::capture
