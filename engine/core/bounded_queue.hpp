// A fixed-capacity, preallocated queue that any number of threads may push to and pop from without
// locks or allocation (D. Vyukov's bounded MPMC queue: one sequence number per cell).
//
// Used twice in the engine: as the latency ring (many producers: the head of the graph records dropped
// frames, the output node records finished ones; one consumer: the log writer) and as the frame pool's
// free list (frames are released from whichever thread finished them).
//
// Progress: try_push and try_pop never block and never wait for another thread; they fail at once when
// the queue is full or empty. A thread preempted between claiming a cell and publishing it only delays
// the consumers of that one cell (they see "empty" until it is published).
//
// Memory order: the cell's sequence number is the only synchronisation of its value: a producer writes
// the value, then stores the sequence with release; a consumer loads it with acquire before it reads the
// value (and the other way round when the cell is recycled). The position counters are claimed by CAS
// and need only relaxed order.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>

namespace headtrack::engine {

template <typename T>
class BoundedQueue {
  static_assert(std::is_trivially_copyable_v<T>, "values are copied into the cells");

 public:
  // capacity is rounded up to a power of two (at least 2).
  explicit BoundedQueue(std::size_t capacity)
      : mask_(round_up_pow2(capacity) - 1), cells_(new Cell[mask_ + 1]) {
    for (std::size_t i = 0; i <= mask_; ++i) {
      cells_[i].sequence.store(i, std::memory_order_relaxed);
    }
  }
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  std::size_t capacity() const noexcept { return mask_ + 1; }

  // False (and nothing written) when the queue is full.
  bool try_push(const T& value) noexcept {
    std::size_t pos = push_pos_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & mask_];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos);
      if (diff == 0) {
        if (push_pos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          cell.value = value;
          cell.sequence.store(pos + 1, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // the cell still holds a value from one lap ago: full
      } else {
        pos = push_pos_.load(std::memory_order_relaxed);
      }
    }
  }

  // False (and `out` untouched) when the queue is empty.
  bool try_pop(T& out) noexcept {
    std::size_t pos = pop_pos_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & mask_];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos + 1);
      if (diff == 0) {
        if (pop_pos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          out = cell.value;
          cell.sequence.store(pos + mask_ + 1, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // not yet published: empty
      } else {
        pos = pop_pos_.load(std::memory_order_relaxed);
      }
    }
  }

  // A snapshot; exact only when no other thread is pushing or popping.
  std::size_t size_approx() const noexcept {
    const std::size_t push = push_pos_.load(std::memory_order_acquire);
    const std::size_t pop = pop_pos_.load(std::memory_order_acquire);
    return push >= pop ? push - pop : 0;
  }

 private:
  // Each cell on its own cache line(s), so that a producer and the consumer working on neighbouring
  // cells do not share a line.
  struct alignas(64) Cell {
    std::atomic<std::size_t> sequence{0};
    T value{};
  };

  static std::size_t round_up_pow2(std::size_t n) {
    std::size_t p = 2;
    while (p < n) {
      p <<= 1;
    }
    return p;
  }

  const std::size_t mask_;
  std::unique_ptr<Cell[]> cells_;
  alignas(64) std::atomic<std::size_t> push_pos_{0};
  alignas(64) std::atomic<std::size_t> pop_pos_{0};
};

}  // namespace headtrack::engine
