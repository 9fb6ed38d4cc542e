// A source handed out at the pace it was recorded, for replaying a recording in real time (track
// --pace): to drive opentrack or a display as live cameras would, or to see the latency a real rate
// gives. Frame i is returned no earlier than start + (t_i - t_0) / speed, where t_i is its timestamp
// (the left camera's; a recording's timestamps.csv, a video's frame times) and start the moment the
// first frame was returned. A source whose timestamps do not increase is paced by its frame rate
// instead (frame i at i / fps). A frame asked for after its moment is returned at once (nothing is
// skipped: the poses are those of the replay at full speed) and counted as late.
//
// Not a thread: read() sleeps on the calling thread until the frame is due. The clock and the sleep
// can be replaced (tests).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "io/frame_source.hpp"

namespace headtrack::io {

struct PaceOptions {
  double speed = 1.0;  // > 0: 2 plays twice as fast, 0.5 at half speed
  // A frame more than this late counts as late (the reader could not keep up with the recording).
  int64_t late_after_ns = 2'000'000;
  std::function<int64_t()> now_ns;              // default: the steady clock
  std::function<void(int64_t)> sleep_until_ns;  // default: sleeps on the steady clock
};

class PacedSource : public FrameSource {
 public:
  // Throws std::invalid_argument for a speed that is not a positive number.
  PacedSource(std::unique_ptr<FrameSource> inner, PaceOptions options = {});

  cv::Size size() const override { return inner_->size(); }
  double fps() const override { return inner_->fps(); }
  int64_t frame_count() const override { return inner_->frame_count(); }
  std::string describe() const override { return inner_->describe(); }
  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override;

  struct Stats {
    int64_t frames = 0;       // returned
    int64_t late = 0;         // returned more than late_after_ns after their moment
    int64_t max_late_ns = 0;  // the latest one
    int64_t slept_ns = 0;     // time spent waiting for frames to be due
  };
  const Stats& stats() const { return stats_; }

 private:
  std::unique_ptr<FrameSource> inner_;
  PaceOptions o_;
  Stats stats_;
  int64_t start_ns_ = 0;
  int64_t first_ts_ = 0;
  int64_t last_ts_ = 0;
  bool by_fps_ = false;  // timestamps did not increase: frame i at i / fps
};

}  // namespace headtrack::io
