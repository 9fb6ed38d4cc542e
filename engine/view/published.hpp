// What a view's encoder thread publishes for the server's threads (live_view.hpp, training_view.hpp):
// the last few frames, each its two images (as the page is sent them, and their BMPs, made on the
// encoder's thread: what the page asks for over loopback) and its state JSON, so that a page that asks
// for the images of the state it got gets those, or the newest ones once they are gone. A JPEG (the
// page from another machine, the MJPEG stream) is encoded on the asking server thread, outside the lock
// (published_image). The owner locks around the rest.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "base/vocabulary.hpp"
#include "engine/view/scene.hpp"

namespace headtrack::engine::view {

struct Published {
  int64_t seq = 0;
  std::shared_ptr<const cv::Mat> left, right;
  std::shared_ptr<const std::string> left_bmp, right_bmp;
  std::string state;
};

// One camera image of a view as the page is sent it, and its BMP (null when `image` is empty).
inline void set_image(Published& p, Side side, cv::Mat image) {
  auto shown = image.empty() ? nullptr : std::make_shared<const cv::Mat>(std::move(image));
  auto bmp = shown ? encode_bmp(*shown) : nullptr;
  (side == Side::kLeft ? p.left : p.right) = std::move(shown);
  (side == Side::kLeft ? p.left_bmp : p.right_bmp) = std::move(bmp);
}

class PublishedFrames {
 public:
  static constexpr size_t kKept = 4;

  void push(Published p) {
    frames_.push_back(std::move(p));
    while (frames_.size() > kKept) frames_.pop_front();
  }
  bool empty() const { return frames_.empty(); }
  Published& newest() { return frames_.back(); }
  // Frame `seq`, or the newest when it is gone; null before the first.
  const Published* find(int64_t seq) const {
    if (frames_.empty()) return nullptr;
    for (const auto& p : frames_)
      if (p.seq == seq) return &p;
    return &frames_.back();
  }
  std::optional<std::string> state(int64_t seq) const {
    const Published* p = find(seq);
    return p != nullptr ? std::optional<std::string>(p->state) : std::nullopt;
  }
  std::shared_ptr<const cv::Mat> image(Side side, int64_t seq) const {
    const Published* p = find(seq);
    if (p == nullptr) return nullptr;
    return side == Side::kLeft ? p->left : p->right;
  }
  std::shared_ptr<const std::string> bmp(Side side, int64_t seq) const {
    const Published* p = find(seq);
    if (p == nullptr) return nullptr;
    return side == Side::kLeft ? p->left_bmp : p->right_bmp;
  }

 private:
  std::deque<Published> frames_;
};

// Backend::image for a view that publishes into `frames` under `mutex`: the BMP made when it was
// published, or a JPEG encoded here, on the asking thread, with the lock released.
inline std::shared_ptr<const std::string> published_image(const PublishedFrames& frames, std::mutex& mutex,
                                                          Side side, int64_t seq, ImageFormat format,
                                                          int jpeg_quality) {
  std::shared_ptr<const cv::Mat> image;
  {
    std::lock_guard lock(mutex);
    if (format == ImageFormat::kBmp) return frames.bmp(side, seq);
    image = frames.image(side, seq);
  }
  return image ? encode_jpeg(*image, jpeg_quality) : nullptr;
}

}  // namespace headtrack::engine::view
