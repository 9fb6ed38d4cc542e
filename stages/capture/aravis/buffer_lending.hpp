// Handing a camera's buffers to the graph: full frames lent without a copy (the cv::Mat is a view of
// the Aravis buffer, which goes back to its stream when the last reference goes, on whatever thread),
// regions and side-by-side halves copied into full-frame images. Internal to capture/aravis/.
#pragma once

#include <arv.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>

namespace headtrack::capture {

// Lending a buffer's pixels to the graph without a copy (a full-frame Mono8 buffer without padding: the
// layout of the frames the engine takes). The cv::Mat's UMatData names the buffer and the camera's
// Lending; when the last Mat that refers to it is released (on whatever thread: a graph worker), the
// buffer goes back to its stream (arv_stream_push_buffer only queues it), or is freed if the stream was
// closed meanwhile (a reconnect, the end of the run): close() takes the lock and forgets the stream.
struct Lending {
  std::mutex mutex;
  ArvStream* stream = nullptr;  // not owned; nullptr once the camera's stream is closed
};

// `buffer`'s pixels as a Mat that owns the buffer until its last reference goes.
cv::Mat lend(ArvBuffer* buffer, const uint8_t* data, cv::Size size, const std::shared_ptr<Lending>& lending);

// A Mono8 buffer's image as Aravis describes it: its region of the sensor, its pixels and their stride.
struct BufferImage {
  gint x = 0, y = 0, w = 0, h = 0;
  gint x_padding = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;
  size_t stride = 0;
  // The pixels the region needs are all there.
  bool complete() const {
    return data != nullptr && w > 0 && h > 0 &&
           size >= stride * static_cast<size_t>(h - 1) + static_cast<size_t>(w);
  }
};

BufferImage image_of(ArvBuffer* buffer);

// Copies a Mono8 buffer's image into `out` (full-frame size). `half` < 0: the buffer holds a region of
// one camera's frame, copied to its place, pixels outside it set to 0. `half` 0 or 1: the buffer is a
// whole side-by-side frame and its left or right half is copied. Returns false if the buffer does not
// fit; `region` is what `out` holds.
bool copy_region(const BufferImage& im, cv::Mat& out, cv::Size full, int half, cv::Rect& region);

}  // namespace headtrack::capture
