// The thesis's latency probe (5.3.6, Sandin's method; `headtrack latency-probe`): the cameras look at a
// square that fills their view (engine/view/probe_square.hpp: a page on the monitor), the probe flips
// it between black and white and times, for each flip, from the moment it commanded the flip
//   input latency   until the first pair of frames that shows the change is in this host's memory (the
//                   capture stage's end: complete, handed to the tracker's pipeline), and
//   end to end      until the first pose showing it left the process (its headtrack packet sent: the
//                   mode and confidence; the opentrack packet goes only with a 3D position),
// over many flips, as distributions. The tracker runs as `track` runs it, on the user's profile.
//
// "Shows the change": each frame's level is the mean brightness of the central part of each image,
// scaled so that 0 is the black level and 1 the white level measured at the start. A frame shows a flip
// to white when both images are above 1/2, to black when both are below 1/2. Hysteresis: before each
// flip the old level must be seen (both images beyond 3/4 of the way to it, i.e. above 3/4 or below 1/4),
// so noise about the half-way mark cannot count as a change. The input latency looks at every pair
// read (the session's tap sees each at the head of the graph, FrameTap::on_read), so pairs the graph
// drops when the tracker is busy do not delay it; end to end looks at the pairs output: when the first
// changed pair was dropped at the head, the next one admitted carries the change out, as it would.
//
// What is not measured: the time from the command to the monitor's light (the browser's drawing, the
// compositor, the monitor's scan-out and pixel response) is inside the input latency, as it is in the
// thesis's procedure; the page's own report of having drawn each flip is kept apart (`page`), so the
// browser's share can be seen. The wait for the camera's next exposure (up to one frame period, on
// average half) is inside it too.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/flow/frame_tap.hpp"
#include "engine/flow/session.hpp"
#include "profiling/percentiles.hpp"

namespace headtrack::profiling {

// A probe that cannot measure: no frames, the cameras do not see the square, it does not settle.
class ProbeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What shows the square.
class ProbeDisplay {
 public:
  virtual ~ProbeDisplay() = default;
  // Shows flip `flip` (1, 2, ..., increasing): white or black. `commanded_ns` (steady clock) is the
  // moment the probe measures from; it is taken just before this call.
  virtual void show(int64_t flip, bool white, int64_t commanded_ns) = 0;
  // When the display reported having drawn `flip` (steady ns), if it says so.
  virtual std::optional<int64_t> shown_ns(int64_t /*flip*/) const { return std::nullopt; }
};

struct ProbeOptions {
  int flips = 100;           // measured flips (after the two that measure the black and white levels)
  int interval_ms = 300;     // between flips: drawn uniformly from [interval, 1.5 x interval]
  int settle_ms = 1000;      // each of the black and white levels is measured over this long
  int timeout_ms = 2000;     // a flip not seen within this is missed; an old level not settled fails
  double region = 0.5;       // the central fraction (width and height) of each image that counts
  double min_contrast = 12;  // gray levels between the black and the white level, each camera
  uint64_t seed = 1;         // the intervals' draw
  int64_t max_missed = 10;   // more missed flips than this: ProbeError
  std::function<void(const std::string&)> log;  // progress lines (may be empty)
};

// One pair as the probe saw it: as it was read (the head of the graph, every pair) or as it was
// output (the output stage, the pairs the graph admitted).
struct ProbeSample {
  int64_t frame_id = -1;
  bool output = false;      // false: as read; true: as output
  int64_t arrival_ns = 0;   // the capture stage's end (steady clock)
  int64_t output_ns = 0;    // output: the pose left the process
  float level[2] = {0, 0};  // mean brightness of each image's central region (left, right)
};

struct ProbeFlip {
  int64_t flip = 0;  // 1, 2, ... (measured flips)
  bool white = false;
  int64_t commanded_ns = 0;
  bool seen = false;             // both: the first pair read and the first output showing it
  int64_t frame_id = -1;         // the first pair read that showed it
  int64_t output_frame_id = -1;  // the first pair output that showed it (later: the first was dropped)
  int64_t input_ns = -1;         // -1: not seen
  int64_t end_to_end_ns = -1;    // -1: not seen
  int64_t page_ns = -1;          // -1: the display did not report it
  float level[2] = {0, 0};       // the first pair's brightness
};

struct ProbeLevels {
  double black[2] = {0, 0}, white[2] = {0, 0};
};

// Finds each flip's first pair showing it, as read and as output: fed the pairs in frame order (each
// kind) and the flips as commanded.
class FlipDetector {
 public:
  explicit FlipDetector(const ProbeLevels& levels);
  // Brightness scaled to 0 (black) .. 1 (white), per side.
  double scaled(int side, float level) const;
  // A flip was commanded (the previous one is finished, seen or given up).
  void command(const ProbeFlip& flip);
  // The next pair; true when it finished the flip in progress (both kinds seen; see flip()).
  bool feed(const ProbeSample& s);
  // Whether the last pair read shows the `white` (or black) level settled: both images beyond 3/4 of
  // the way to it.
  bool settled(bool white) const;
  bool pending() const { return pending_; }
  void give_up() { pending_ = false; }
  const ProbeFlip& flip() const { return flip_; }

 private:
  bool shows(const ProbeSample& s) const;

  ProbeLevels levels_;
  ProbeFlip flip_;
  bool pending_ = false;
  bool have_last_ = false;
  ProbeSample last_;
};

struct ProbeReport {
  ProbeLevels levels;
  std::vector<ProbeFlip> flips;
  Summary input, end_to_end, page;  // ns
  int64_t seen = 0, missed = 0;
  int64_t dropped_first = 0;  // flips whose first changed pair was dropped at the head (end to end: the next)
  double camera_fps = 0;
  engine::flow::SessionResult session;
  // The summary as printed (several lines) and as files.
  std::string text() const;
  std::string csv() const;
  std::string yaml() const;
};

// The tap the session feeds (SessionDescription::tap) and the procedure.
class LatencyProbe {
 public:
  explicit LatencyProbe(const ProbeOptions& options);
  ~LatencyProbe();
  LatencyProbe(const LatencyProbe&) = delete;
  LatencyProbe& operator=(const LatencyProbe&) = delete;

  // For SessionDescription::tap (the probe's tap, one per probe).
  std::function<std::shared_ptr<engine::flow::FrameTap>(engine::flow::Session&)> tap();

  // Runs `session` (live cameras, built with tap()) on a thread of its own: waits for frames, measures
  // the black and the white level, flips `options.flips` times, stops the session. Throws ProbeError
  // when it cannot measure (the session is stopped first).
  ProbeReport run(engine::flow::Session& session, ProbeDisplay& display);
  // Ends run() early (its report then holds the flips made); async-signal-safe.
  void request_stop();

  class Tap;

 private:
  ProbeOptions o_;
  std::shared_ptr<Tap> tap_;
  std::atomic<bool> stop_{false};
};

}  // namespace headtrack::profiling
