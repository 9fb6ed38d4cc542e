// A frame source that ends early when asked: read() returns false once `stop()` is true, as at the end
// of the source. `headtrack track` wraps a recording or a video in it so that Ctrl-C ends the run the
// way the end of the input does: every frame read so far is processed, the outputs are finished and the
// end report printed (a live camera has its own stop, capture/camera_source.hpp).
#pragma once

#include <memory>

#include "io/frame_source.hpp"

namespace headtrack::io {

class StoppableSource final : public FrameSource {
 public:
  // `stop` must be safe to call from the thread that reads (e.g. a load of a signal flag).
  StoppableSource(std::unique_ptr<FrameSource> inner, bool (*stop)())
      : inner_(std::move(inner)), stop_(stop) {}

  cv::Size size() const override { return inner_->size(); }
  double fps() const override { return inner_->fps(); }
  int64_t frame_count() const override { return inner_->frame_count(); }
  std::string describe() const override { return inner_->describe(); }
  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override {
    if (stop_()) {
      stopped_ = true;
      return false;
    }
    return inner_->read(left, right, info);
  }
  // True when a read was refused because stop() said so.
  bool stopped() const { return stopped_; }

 private:
  std::unique_ptr<FrameSource> inner_;
  bool (*stop_)();
  bool stopped_ = false;
};

}  // namespace headtrack::io
