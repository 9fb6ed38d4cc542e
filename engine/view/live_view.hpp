// The live view of a tracking session (`track --view`): a tap on the session's frames (frame_tap.hpp)
// that feeds the page's server (server.hpp).
//
// The tracker's side (on_frame, in the output stage) never waits: it counts the frame, keeps the last
// seconds' positions and latencies in rings of its own, and at most once per display period (30 fps by
// default, and the input's last frame) copies the two level-0 images (after shading correction and
// rectification) with those rings into the back slot of a triple buffer and swaps it with the middle
// one, a single atomic exchange. The slots' buffers are allocated and touched when the view starts, so a
// copy never page-faults. A thread of its own at the lowest priority (SCHED_IDLE: it runs only on a core
// no tracker thread wants, and yields at once to one that wakes) takes the newest middle slot when it is
// free to, reduces images wider than max_image_width by 2, 4, ..., makes their BMPs and the state JSON
// and publishes them to the server (a JPEG, for a page on another machine, is made by the server's
// thread that is asked for it). A frame the encoder had no time for is overwritten by the next one:
// dropped, never queued.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "engine/flow/bodies.hpp"
#include "engine/flow/frame_tap.hpp"
#include "engine/view/published.hpp"
#include "engine/view/scene.hpp"
#include "engine/view/server.hpp"

namespace headtrack::engine::flow {
class Session;
}

namespace headtrack::engine::view {

struct ViewOptions {
  Address address;
  double display_fps = 30;  // frames taken for the page per second at most
  double history_s = 3;     // the trail of positions, and the window of the latency percentiles
  int jpeg_quality = 85;
  // The page's images at most this wide: a wider frame is reduced by 2, 4, ... (an area average, on the
  // encoder's thread; the page draws it at the frame's size, the windows in the frame's pixels). At
  // 640x480 this cuts a JPEG's cost about 4x and a BMP's size 4x (bench/RESULTS.md, issue 16).
  int max_image_width = 320;
  // The encoder's thread at SCHED_IDLE (server.hpp); false: nice 19, for tests of the tap's rules (at
  // SCHED_IDLE test_view_http took 20-25 s instead of 9-10 s at load 12).
  bool idle_priority = true;
};

class LiveView final : public flow::FrameTap, public Backend {
 public:
  // Starts the server (throws std::runtime_error naming the address when it cannot listen) and the
  // encoder thread.
  LiveView(const ViewOptions& options, SceneInfo scene);
  ~LiveView() override;
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  std::string url() const { return server_->url(); }
  int port() const { return server_->port(); }

  // flow::FrameTap (the tracker's side).
  void on_frame(const flow::FrameWork& w, bool last) noexcept override;
  void on_drop(DropReason reason) noexcept override;
  void on_end() noexcept override;

  // Backend (the server's threads).
  std::string info_json() override;
  std::optional<std::string> state_json(int64_t seq) override;
  std::shared_ptr<const std::string> image(Side side, int64_t seq, ImageFormat format) override;
  std::optional<int64_t> wait_newer(int64_t after, std::chrono::milliseconds timeout) override;

  // What became of the frames: offered (every on_frame), taken (copied for the page), published
  // (encoded; the others were overwritten before the encoder got to them).
  struct Counts {
    int64_t offered = 0, taken = 0, published = 0;
  };
  Counts counts() const;
  // Waits until every frame taken so far is published or overwritten (tests, and the end of a run).
  void flush();

  static constexpr int kHistory = 1024;     // frames in the rings
  static constexpr int kTrailPoints = 150;  // positions in a state's trail at most

 private:
  struct TrailPoint {
    int64_t t_ns = 0;
    float x = 0, y = 0, z = 0;
  };
  struct LatencyPoint {
    int64_t t_ns = 0;
    std::array<float, kStageCount> stage_us{};  // < 0: not stamped
    float end_to_end_us = -1;
    int64_t camera_ns = 0;
  };
  template <class T>
  struct Ring {
    std::array<T, kHistory> items{};
    int head = 0, size = 0;
    void push(const T& v) {
      items[static_cast<size_t>(head)] = v;
      head = (head + 1) % kHistory;
      size = std::min(size + 1, kHistory);
    }
  };
  struct Snapshot {
    cv::Mat left, right;
    track::Pose pose, previous, before;
    bool has_previous = false, has_before = false;
    int64_t t_ns = 0;
    bool last = false;
    int64_t frames = 0, located = 0, tracking = 0;
    Ring<TrailPoint> trail;
    Ring<LatencyPoint> latency;
  };

  void encoder();
  // The reduction (1, 2, 4, ...) of a frame `width` wide for the page.
  int reduction(int width) const;
  // Every frame taken so far is published or was overwritten (with mutex_ held).
  bool all_published() const;
  std::string state_of(const Snapshot& s, int64_t seq) const;

  ViewOptions options_;
  SceneInfo scene_;
  std::string info_;
  int64_t period_ns_ = 0;

  // The tracker's side (one thread at a time: the output stage).
  int64_t last_taken_ns_ = 0;
  bool taken_any_ = false;
  int64_t frames_ = 0, located_ = 0, tracking_ = 0;
  track::Pose previous_, before_;
  int seen_ = 0;  // poses before this frame, up to 2
  Ring<TrailPoint> trail_;
  Ring<LatencyPoint> latency_;
  std::atomic<int64_t> offered_{0}, taken_{0};
  std::array<std::atomic<int64_t>, kDropReasonCount> dropped_{};
  std::atomic<bool> finished_{false};

  // The triple buffer: back (the tracker's), middle (exchanged), front (the encoder's).
  static constexpr int kDirty = 4;
  std::array<Snapshot, 3> slots_;
  int back_ = 0;
  std::atomic<int> middle_{1};
  int front_ = 2;
  std::atomic<uint64_t> wake_{0};  // bumped (and notified) on each new middle slot and at the end
  std::atomic<bool> stop_{false};

  // The encoder's output, for the server.
  mutable std::mutex mutex_;
  std::condition_variable published_cv_;
  PublishedFrames published_;  // the last few, so a page's state and its images match
  int64_t published_count_ = 0;
  std::atomic<int64_t> overwritten_{0};  // taken, then replaced in the middle slot before the encoder

  // The encoder's scratch for state_of (its thread only).
  mutable std::array<std::vector<float>, kStageCount> stage_scratch_;
  mutable std::vector<float> e2e_scratch_;

  std::thread encoder_thread_;
  std::unique_ptr<Server> server_;
};

// The session's tap (SessionDescription::tap) for `--view`: a LiveView of the session, kept in *view
// as well (for its url).
std::function<std::shared_ptr<flow::FrameTap>(flow::Session&)> live_view_tap(const ViewOptions& options,
                                                                             std::shared_ptr<LiveView>* view);

}  // namespace headtrack::engine::view
