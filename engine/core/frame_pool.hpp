// Frames in a fixed pool of aligned buffers, handed out and returned through RAII handles.
//
// Buffer contract (what stages may rely on when they get a pooled frame's images):
//   - left and right are CV_8UC1 cv::Mat headers over the pool's memory (no copy, no refcount: the pool
//     owns the memory, the Mat does not);
//   - every row starts on a 64-byte boundary: the stride (Mat::step) is the width rounded up to a
//     multiple of 64, so rows never share a cache line with another row's first bytes;
//   - the bytes between width and stride are padding: writable, never read by the engine.
// All memory is allocated once, in the constructor; acquiring and releasing never allocates.
//
// Threads: try_acquire() and releases (a handle's destructor or reset()) may run on any threads at once;
// the free list is a lock-free queue (bounded_queue.hpp). One handle has one owner at a time: moving it
// to another thread is fine, using one handle from two threads at once is not.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "engine/core/bounded_queue.hpp"
#include "engine/core/latency_record.hpp"

namespace headtrack::engine {

class FramePool;

// One stereo frame. Lives in the pool for the pool's lifetime and is never copied or moved; the handle
// says who may touch it now.
struct alignas(64) Frame {
  cv::Mat left;   // CV_8UC1, size of the pool, over pooled memory
  cv::Mat right;  // same
  int64_t frame_id = -1;
  int64_t left_timestamp_ns = kNoTime;  // camera timestamps
  int64_t right_timestamp_ns = kNoTime;
  LatencyRecord record;

  Frame() = default;
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;

  // True while left and right still point at this frame's pooled buffers, with the pool's size and type.
  // A source that got a Mat of another size or type would have reallocated it (FrameSource::read); the
  // capture adapter checks this to catch that (the pool restores the headers when the frame returns).
  bool images_in_pool() const noexcept {
    return left.data == left_memory_ && right.data == right_memory_ && left.type() == CV_8UC1 &&
           right.type() == CV_8UC1 && left.size() == pool_size_ && right.size() == pool_size_;
  }

 private:
  friend class FramePool;
  friend class FrameHandle;
  FramePool* pool_ = nullptr;
  uint32_t index_ = 0;
  const uint8_t* left_memory_ = nullptr;
  const uint8_t* right_memory_ = nullptr;
  cv::Size pool_size_;
};

// Owns one pooled frame; returns it to the pool when destroyed or reset. Move-only.
class FrameHandle {
 public:
  FrameHandle() noexcept = default;
  FrameHandle(FrameHandle&& other) noexcept : frame_(other.frame_) { other.frame_ = nullptr; }
  FrameHandle& operator=(FrameHandle&& other) noexcept {
    if (this != &other) {
      reset();
      frame_ = other.frame_;
      other.frame_ = nullptr;
    }
    return *this;
  }
  FrameHandle(const FrameHandle&) = delete;
  FrameHandle& operator=(const FrameHandle&) = delete;
  ~FrameHandle() { reset(); }

  explicit operator bool() const noexcept { return frame_ != nullptr; }
  Frame* get() const noexcept { return frame_; }
  Frame* operator->() const noexcept { return frame_; }
  Frame& operator*() const noexcept { return *frame_; }

  // Returns the frame to its pool now; the handle becomes empty.
  void reset() noexcept;

  // Gives up ownership without returning the frame: for passing frames through message queues that need
  // copyable values (a raw pointer), to be taken back with adopt() at the end. A released frame that is
  // never adopted is lost to the pool until the pool is destroyed.
  [[nodiscard]] Frame* release() noexcept {
    Frame* f = frame_;
    frame_ = nullptr;
    return f;
  }
  // Takes ownership of a frame that release() gave up.
  static FrameHandle adopt(Frame* frame) noexcept { return FrameHandle(frame); }

 private:
  friend class FramePool;
  explicit FrameHandle(Frame* f) noexcept : frame_(f) {}
  Frame* frame_ = nullptr;
};

class FramePool {
 public:
  // `count` frames of two `size` CV_8UC1 images each. Throws std::invalid_argument on an empty size or
  // a count of 0.
  FramePool(cv::Size size, std::size_t count);
  // Every handle must have been returned first (checked by an assertion in debug builds).
  ~FramePool();
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  // A free frame with a cleared record and reset image headers, or an empty handle when every frame is
  // in use. Never blocks, never allocates: the live head drops the camera frame when this fails.
  FrameHandle try_acquire() noexcept;

  cv::Size size() const noexcept { return size_; }
  std::size_t capacity() const noexcept { return count_; }
  // Bytes from one row to the next: width rounded up to a multiple of 64.
  std::size_t stride() const noexcept { return stride_; }
  // Frames free now (a snapshot while other threads acquire or release).
  std::size_t available() const noexcept { return free_.size_approx(); }

 private:
  friend class FrameHandle;
  void give_back(Frame* f) noexcept;
  void reset_frame(Frame& f) noexcept;

  struct AlignedFree {
    void operator()(uint8_t* p) const noexcept;
  };

  cv::Size size_;
  std::size_t count_;
  std::size_t stride_;
  std::size_t image_bytes_;  // one image, rounded up to a multiple of 64
  std::unique_ptr<uint8_t, AlignedFree> memory_;
  std::unique_ptr<Frame[]> frames_;
  BoundedQueue<uint32_t> free_;
};

}  // namespace headtrack::engine
