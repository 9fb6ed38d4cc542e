#include "engine/view/training_view.hpp"

#include <fmt/format.h>

#include <cmath>

namespace headtrack::engine::view {

namespace {

std::string box_json(const std::optional<cv::Rect2d>& r) {
  if (!r) return "null";
  return fmt::format("[{:.1f},{:.1f},{:.1f},{:.1f}]", r->x, r->y, r->width, r->height);
}

}  // namespace

TrainingView::TrainingView(const ViewOptions& options, SceneInfo scene) : options_(options) {
  if (!(options_.display_fps > 0)) throw std::invalid_argument("the view's display rate must be > 0");
  scene.mode = "train";
  info_ = view::info_json(scene);
  period_ns_ = static_cast<int64_t>(1e9 / options_.display_fps);
  encoder_thread_ = std::thread([this] { encoder(); });
  try {
    server_ = std::make_unique<Server>(options_.address, *this);
  } catch (...) {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    pending_cv_.notify_one();
    encoder_thread_.join();
    throw;
  }
}

TrainingView::~TrainingView() {
  server_.reset();  // no request reads the published frames any more
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  pending_cv_.notify_one();
  encoder_thread_.join();
}

void TrainingView::show(const cv::Mat& left, const cv::Mat& right, const TrainingState& state, bool force) {
  const int64_t now = steady_now_ns();
  const bool copy = force || !copied_any_ || now - last_copy_ns_ >= period_ns_;
  if (!copy) {
    update(state);
    return;
  }
  copied_any_ = true;
  last_copy_ns_ = now;
  {
    std::lock_guard lock(mutex_);
    if (pending_) ++handled_;  // replaced before the encoder took it
    left.copyTo(pending_left_);
    right.copyTo(pending_right_);
    pending_images_ = true;
    pending_state_ = state;
    pending_ = true;
    ++submitted_;
  }
  pending_cv_.notify_one();
}

void TrainingView::update(const TrainingState& state) {
  {
    std::lock_guard lock(mutex_);
    if (pending_) ++handled_;
    pending_state_ = state;  // images already pending stay pending
    pending_ = true;
    ++submitted_;
  }
  pending_cv_.notify_one();
}

void TrainingView::flush() {
  std::unique_lock lock(mutex_);
  published_cv_.wait(lock, [&] { return handled_ >= submitted_ || stop_; });
}

void TrainingView::encoder() {
  lower_this_thread_priority(false);  // nice 19: the trainer is not latency-bound, the page should move
  cv::Mat left, right;
  while (true) {
    TrainingState state;
    bool images = false;
    int64_t seq = 0;
    {
      std::unique_lock lock(mutex_);
      pending_cv_.wait(lock, [&] { return pending_ || stop_; });
      if (stop_) return;
      state = pending_state_;
      images = pending_images_;
      if (images) {
        cv::swap(left, pending_left_);
        cv::swap(right, pending_right_);
      }
      pending_ = pending_images_ = false;
      seq = published_count_;
    }
    Published out;
    out.seq = seq;
    if (images) {
      set_image(out, Side::kLeft, left.clone());
      set_image(out, Side::kRight, right.clone());
    }
    out.state = state_of(state, seq);
    std::lock_guard lock(mutex_);
    if (images) {
      last_images_ = out;
    } else {
      out.left = last_images_.left;
      out.right = last_images_.right;
      out.left_bmp = last_images_.left_bmp;
      out.right_bmp = last_images_.right_bmp;
    }
    ++published_count_;
    ++handled_;
    published_.push(std::move(out));
    published_cv_.notify_all();
  }
}

std::string TrainingView::state_of(const TrainingState& s, int64_t seq) const {
  const bool finished = s.phase == "done" || s.phase == "failed";
  return fmt::format(
      "{{\"seq\":{},\"frame\":{},\"training\":{{\"phase\":{},\"recorded\":{},\"frames\":{},\"trained\":{},"
      "\"step\":{},\"countdown_s\":{},\"message\":{}}},\"left_box\":{},\"right_box\":{},\"finished\":{}}}",
      seq, seq, json_string(s.phase), s.recorded, s.frames, s.trained, json_string(s.step),
      std::isfinite(s.countdown_s) && s.countdown_s >= 0 ? fmt::format("{:.1f}", s.countdown_s) : "null",
      json_string(s.message), box_json(s.left), box_json(s.right), finished);
}

std::optional<std::string> TrainingView::state_json(int64_t seq) {
  std::lock_guard lock(mutex_);
  return published_.state(seq);
}

std::shared_ptr<const std::string> TrainingView::image(Side side, int64_t seq, ImageFormat format) {
  return published_image(published_, mutex_, side, seq, format, options_.jpeg_quality);
}

std::optional<int64_t> TrainingView::wait_newer(int64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  published_cv_.wait_for(lock, timeout, [&] { return published_count_ - 1 > after || stop_; });
  return published_count_ - 1;
}

}  // namespace headtrack::engine::view
