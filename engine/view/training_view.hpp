// The page of `train --view` (the page's training mode, info "mode":"train"): while the training frames
// are recorded from live cameras, the cameras' images (after shading correction and rectification) with
// the ellipse that will seed training and the frames recorded of N; then, while training, the frames
// the training collectors follow (with the face window they follow in each camera) and the progress of
// the banks; at the end, where the profile went or why training failed.
//
// The trainer's side (show, update) never waits for an encoder: it copies the two images at most once
// per display period into one pending slot under a mutex held only for the copy, and a thread of its
// own at the lowest priority (nice 19) encodes the newest pending slot; a slot it had no time
// for is replaced by the next one, never queued.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "engine/view/live_view.hpp"
#include "engine/view/published.hpp"
#include "engine/view/scene.hpp"
#include "engine/view/server.hpp"

namespace headtrack::engine::view {

struct TrainingState {
  // "waiting" (for the face, live with --auto-ellipse), "countdown" (the ellipse is shown before the
  // recording starts), "recording", "saving" (--keep-recording), "training", "done", "failed".
  std::string phase = "waiting";
  int recorded = 0;                       // live: frames recorded so far
  int frames = 0;                         // N, the training frames
  int trained = 0;                        // training frames the collectors followed so far
  std::string step;                       // training: "frames", "left banks", "right banks"
  double countdown_s = -1;                // "countdown": seconds until the recording starts
  std::optional<cv::Rect2d> left, right;  // the seed ellipse's box (training: the followed face)
  std::string message;                    // what the user should know (no face yet, the profile, an error)
};

class TrainingView final : public Backend {
 public:
  // Starts the server (std::runtime_error naming the address when it cannot listen) and the encoder.
  // scene.mode is set to "train".
  TrainingView(const ViewOptions& options, SceneInfo scene);
  ~TrainingView() override;
  TrainingView(const TrainingView&) = delete;
  TrainingView& operator=(const TrainingView&) = delete;

  std::string url() const { return server_->url(); }
  int port() const { return server_->port(); }

  // The images and the state; the images are copied only when a display period has passed since the
  // last copy, or `force` (a phase's first or last frame), otherwise only the state is taken.
  void show(const cv::Mat& left, const cv::Mat& right, const TrainingState& state, bool force = false);
  // Whether show() would copy the images now (a display period since the last copy).
  bool images_due() const { return !copied_any_ || steady_now_ns() - last_copy_ns_ >= period_ns_; }
  // The state alone (the last images stay).
  void update(const TrainingState& state);
  // Waits until what was last shown or updated is published (before the end of a run).
  void flush();

  std::string info_json() override { return info_; }
  std::optional<std::string> state_json(int64_t seq) override;
  std::shared_ptr<const std::string> image(Side side, int64_t seq, ImageFormat format) override;
  std::optional<int64_t> wait_newer(int64_t after, std::chrono::milliseconds timeout) override;

 private:
  void encoder();
  std::string state_of(const TrainingState& s, int64_t seq) const;

  ViewOptions options_;
  std::string info_;
  int64_t period_ns_ = 0;
  int64_t last_copy_ns_ = 0;  // the trainer's side
  bool copied_any_ = false;

  std::mutex mutex_;
  std::condition_variable pending_cv_, published_cv_;
  bool pending_ = false, pending_images_ = false, stop_ = false;
  cv::Mat pending_left_, pending_right_;
  TrainingState pending_state_;
  int64_t submitted_ = 0;  // updates handed to the encoder (published or replaced)
  int64_t handled_ = 0;    // of those, published or replaced by a newer one
  PublishedFrames published_;
  int64_t published_count_ = 0;
  Published last_images_;  // the last images published (their seq and state unused)

  std::thread encoder_thread_;
  std::unique_ptr<Server> server_;
};

}  // namespace headtrack::engine::view
