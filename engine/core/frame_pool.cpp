#include "engine/core/frame_pool.hpp"

#include <thread>

#include <algorithm>
#include <cassert>
#include <new>
#include <stdexcept>
#include <string>

namespace headtrack::engine {
namespace {

constexpr std::size_t kAlign = 64;

std::size_t round_up(std::size_t n, std::size_t to) {
  return (n + to - 1) / to * to;
}

}  // namespace

void FrameHandle::reset() noexcept {
  if (frame_ == nullptr) {
    return;
  }
  Frame* f = frame_;
  frame_ = nullptr;
  f->pool_->give_back(f);
}

void FramePool::AlignedFree::operator()(uint8_t* p) const noexcept {
  ::operator delete (p, std::align_val_t{kAlign});
}

FramePool::FramePool(cv::Size size, std::size_t count)
    : size_(size),
      count_(count),
      stride_(round_up(static_cast<std::size_t>(std::max(size.width, 0)), kAlign)),
      image_bytes_(round_up(stride_ * static_cast<std::size_t>(std::max(size.height, 0)), kAlign)),
      free_(count == 0 ? 2 : count) {
  if (size.width <= 0 || size.height <= 0) {
    throw std::invalid_argument("frame pool: image size " + std::to_string(size.width) + "x" +
                                std::to_string(size.height) + " is empty");
  }
  if (count == 0 || count > UINT32_MAX) {
    throw std::invalid_argument("frame pool: frame count must be 1..2^32-1");
  }
  memory_.reset(static_cast<uint8_t*>(::operator new (2 * image_bytes_ * count_, std::align_val_t{kAlign})));
  frames_ = std::make_unique<Frame[]>(count_);
  for (std::size_t i = 0; i < count_; ++i) {
    frames_[i].pool_ = this;
    frames_[i].index_ = static_cast<uint32_t>(i);
    reset_frame(frames_[i]);
    const bool pushed = free_.try_push(static_cast<uint32_t>(i));
    assert(pushed && "the free list holds every frame");
    (void)pushed;
  }
}

FramePool::~FramePool() {
  assert(free_.size_approx() == count_ && "every frame handle must be returned first");
}

FrameHandle FramePool::try_acquire() noexcept {
  uint32_t index = 0;
  if (!free_.try_pop(index)) {
    return FrameHandle();
  }
  return FrameHandle(&frames_[index]);
}

void FramePool::reset_frame(Frame& f) noexcept {
  uint8_t* base = memory_.get() + 2 * image_bytes_ * f.index_;
  // Fresh headers over the pooled memory: if a user replaced a header (assigned another Mat), the frame
  // still gets its own buffers back. A 2-D Mat header over external data allocates nothing.
  f.left = cv::Mat(size_.height, size_.width, CV_8UC1, base, stride_);
  f.right = cv::Mat(size_.height, size_.width, CV_8UC1, base + image_bytes_, stride_);
  f.left_memory_ = base;
  f.right_memory_ = base + image_bytes_;
  f.pool_size_ = size_;
  f.frame_id = -1;
  f.left_timestamp_ns = kNoTime;
  f.right_timestamp_ns = kNoTime;
  f.record.clear();
}

void FramePool::give_back(Frame* f) noexcept {
  // Reset on the releasing thread, before publishing: the push (release) orders these writes before the
  // next acquirer's pop (acquire).
  reset_frame(*f);
  // The free list holds at most count_ indices and has room for at least count_, so a failed push is
  // never "full": it is a consumer that has claimed the cell this push needs and not yet released it
  // (the bounded queue's progress note). Dropping the index there lost frames from the pool under
  // contention (seen in FramePool.ConcurrentAcquireAndReleaseFromManyThreads); retry until it lands.
  while (!free_.try_push(f->index_)) {
    std::this_thread::yield();
  }
}

}  // namespace headtrack::engine
