#include "engine/core/frame_pool.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>
#include <type_traits>
#include <vector>

// Counts heap allocations made by this thread while counting is on, to check that acquiring and
// releasing frames allocates nothing after the pool is built.
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  if (g_count_allocations) {
    ++g_allocations;
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace headtrack::engine {
namespace {

static_assert(!std::is_copy_constructible_v<FrameHandle>);
static_assert(!std::is_copy_assignable_v<FrameHandle>);
static_assert(std::is_nothrow_move_constructible_v<FrameHandle>);
static_assert(std::is_nothrow_move_assignable_v<FrameHandle>);

bool aligned64(const void* p) {
  return reinterpret_cast<uintptr_t>(p) % 64 == 0;
}

TEST(FramePool, ImagesAreAlignedHeadersOverPooledMemory) {
  FramePool pool(cv::Size(321, 17), 3);
  EXPECT_EQ(pool.stride(), 384u);
  EXPECT_EQ(pool.capacity(), 3u);
  EXPECT_EQ(pool.available(), 3u);
  std::vector<FrameHandle> held;
  std::vector<const uint8_t*> starts;
  for (int i = 0; i < 3; ++i) {
    FrameHandle h = pool.try_acquire();
    ASSERT_TRUE(h);
    for (const cv::Mat* m : {&h->left, &h->right}) {
      EXPECT_EQ(m->type(), CV_8UC1);
      EXPECT_EQ(m->size(), cv::Size(321, 17));
      EXPECT_EQ(m->step[0], 384u);
      EXPECT_EQ(m->u, nullptr) << "the Mat must not own (or refcount) pooled memory";
      for (int y = 0; y < m->rows; ++y) {
        EXPECT_TRUE(aligned64(m->ptr(y))) << "row " << y;
      }
      starts.push_back(m->data);
    }
    held.push_back(std::move(h));
  }
  // Six distinct images that do not overlap.
  std::sort(starts.begin(), starts.end());
  for (std::size_t i = 1; i < starts.size(); ++i) {
    EXPECT_GE(starts[i] - starts[i - 1], 384 * 17);
  }
  // Writing through the header writes the pool's memory (no copy).
  held[0]->left.setTo(7);
  const uint8_t* p = held[0]->left.data;
  EXPECT_EQ(p[0], 7);
  EXPECT_EQ(p[384 * 16 + 320], 7);
}

TEST(FramePool, RejectsEmptySizeOrCount) {
  EXPECT_THROW(FramePool(cv::Size(0, 10), 2), std::invalid_argument);
  EXPECT_THROW(FramePool(cv::Size(10, 10), 0), std::invalid_argument);
}

TEST(FramePool, TryAcquireFailsWhenEmptyAndRecoversOnRelease) {
  FramePool pool(cv::Size(64, 8), 2);
  FrameHandle a = pool.try_acquire();
  FrameHandle b = pool.try_acquire();
  ASSERT_TRUE(a);
  ASSERT_TRUE(b);
  EXPECT_NE(a.get(), b.get());
  EXPECT_EQ(pool.available(), 0u);
  FrameHandle c = pool.try_acquire();
  EXPECT_FALSE(c) << "an empty pool fails at once";
  Frame* const a_frame = a.get();
  a.reset();
  EXPECT_FALSE(a);
  EXPECT_EQ(pool.available(), 1u);
  c = pool.try_acquire();
  ASSERT_TRUE(c);
  EXPECT_EQ(c.get(), a_frame);
}

TEST(FramePool, MovingTransfersOwnershipAndMoveAssignReturnsTheOldFrame) {
  FramePool pool(cv::Size(64, 8), 2);
  FrameHandle a = pool.try_acquire();
  Frame* const fa = a.get();
  FrameHandle moved(std::move(a));
  EXPECT_FALSE(a);  // NOLINT(bugprone-use-after-move): the moved-from state is what is tested
  EXPECT_EQ(moved.get(), fa);
  FrameHandle b = pool.try_acquire();
  EXPECT_EQ(pool.available(), 0u);
  b = std::move(moved);  // b's frame goes back to the pool
  EXPECT_EQ(b.get(), fa);
  EXPECT_EQ(pool.available(), 1u);
  { FrameHandle scoped = pool.try_acquire(); }
  EXPECT_EQ(pool.available(), 1u) << "the destructor returns the frame";
}

TEST(FramePool, AReturnedFrameComesBackClearedWithItsOwnBuffers) {
  FramePool pool(cv::Size(64, 8), 1);
  FrameHandle h = pool.try_acquire();
  const uint8_t* left_mem = h->left.data;
  h->frame_id = 42;
  h->left_timestamp_ns = 5;
  h->record.frame_id = 42;
  h->record.stamp_start(Stage::tracker, 100);
  h->record.drop = DropReason::no_token;
  EXPECT_TRUE(h->images_in_pool());
  h->left = cv::Mat(8, 64, CV_8UC1, cv::Scalar(1));  // a careless stage replaced the header
  EXPECT_FALSE(h->images_in_pool());
  h.reset();
  h = pool.try_acquire();
  ASSERT_TRUE(h);
  EXPECT_EQ(h->frame_id, -1);
  EXPECT_EQ(h->left_timestamp_ns, kNoTime);
  EXPECT_EQ(h->record.frame_id, -1);
  EXPECT_FALSE(h->record.has_stage(Stage::tracker));
  EXPECT_EQ(h->record.start_ns[index_of(Stage::tracker)], kNoTime);
  EXPECT_EQ(h->record.drop, DropReason::none);
  EXPECT_EQ(h->left.data, left_mem);
  EXPECT_EQ(h->left.step[0], 64u);
  EXPECT_TRUE(h->images_in_pool());
}

TEST(FramePool, ReleaseAndAdoptPassAFrameAsARawPointer) {
  FramePool pool(cv::Size(64, 8), 2);
  FrameHandle h = pool.try_acquire();
  Frame* raw = h.release();
  EXPECT_FALSE(h);
  EXPECT_EQ(pool.available(), 1u) << "a released frame is still out of the pool";
  FrameHandle back = FrameHandle::adopt(raw);
  EXPECT_EQ(back.get(), raw);
  back.reset();
  EXPECT_EQ(pool.available(), 2u);
}

TEST(FramePool, AcquireAndReleaseDoNotAllocateAfterConstruction) {
  FramePool pool(cv::Size(320, 240), 4);
  {
    FrameHandle warm = pool.try_acquire();  // first use
  }
  g_allocations = 0;
  g_count_allocations = true;
  for (int i = 0; i < 1000; ++i) {
    FrameHandle a = pool.try_acquire();
    FrameHandle b = pool.try_acquire();
    a->frame_id = i;
    a->left.at<uint8_t>(0, 0) = static_cast<uint8_t>(i);
    a->record.stamp_start(Stage::capture);
    a->record.stamp_end(Stage::capture);
    FrameHandle c = std::move(b);
    Frame* raw = c.release();
    FrameHandle d = FrameHandle::adopt(raw);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0);
  EXPECT_EQ(pool.available(), 4u);
}

// Frames acquired and released on several threads at once: no frame is ever held twice, a frame comes
// back cleared, and one holder's image writes are all there for it. Run under ThreadSanitizer in CI.
TEST(FramePool, ConcurrentAcquireAndReleaseFromManyThreads) {
  constexpr int kThreads = 4;
  constexpr int kIterations = 3000;
  FramePool pool(cv::Size(64, 4), 3);
  std::vector<Frame*> frames;
  {
    std::vector<FrameHandle> all;
    for (std::size_t i = 0; i < pool.capacity(); ++i) {
      all.push_back(pool.try_acquire());
    }
    for (const auto& h : all) {
      frames.push_back(h.get());
    }
  }
  std::vector<std::atomic<bool>> held(frames.size());
  std::atomic<bool> failure{false};
  std::atomic<long> acquired{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      const auto mark = static_cast<uint8_t>(t + 1);
      for (int i = 0; i < kIterations; ++i) {
        FrameHandle h = pool.try_acquire();
        if (!h) {
          std::this_thread::yield();
          continue;
        }
        acquired.fetch_add(1, std::memory_order_relaxed);
        const auto index =
            static_cast<std::size_t>(std::find(frames.begin(), frames.end(), h.get()) - frames.begin());
        if (index >= frames.size() || held[index].exchange(true, std::memory_order_acq_rel)) {
          failure = true;
        }
        if (h->frame_id != -1 || h->record.has_stage(Stage::shading_l)) {
          failure = true;  // not cleared
        }
        h->frame_id = t;
        h->left.setTo(mark);
        h->record.stamp_start(Stage::shading_l);
        h->record.stamp_end(Stage::shading_l);
        for (int y = 0; y < h->left.rows; ++y) {
          for (int x = 0; x < h->left.cols; ++x) {
            if (h->left.at<uint8_t>(y, x) != mark) {
              failure = true;
            }
          }
        }
        if (index < frames.size()) {
          held[index].store(false, std::memory_order_release);
        }
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  EXPECT_FALSE(failure.load());
  EXPECT_GT(acquired.load(), 0);
  EXPECT_EQ(pool.available(), pool.capacity());
}

// A frame acquired on one thread, handed over as a raw pointer through a queue, and returned to the pool
// from another thread (the graph's shape: the head acquires, the output node releases).
TEST(FramePool, FramesReleasedOnAnotherThread) {
  constexpr int kFrames = 2000;
  FramePool pool(cv::Size(32, 2), 4);
  BoundedQueue<Frame*> pipe(8);
  std::atomic<bool> bad{false};
  std::thread consumer([&] {
    for (int received = 0; received < kFrames;) {
      Frame* f = nullptr;
      if (!pipe.try_pop(f)) {
        std::this_thread::yield();
        continue;
      }
      FrameHandle h = FrameHandle::adopt(f);
      if (h->frame_id != received || h->left.at<uint8_t>(1, 31) != static_cast<uint8_t>(received)) {
        bad = true;
      }
      ++received;
    }
  });
  for (int i = 0; i < kFrames;) {
    FrameHandle h = pool.try_acquire();
    if (!h) {
      std::this_thread::yield();
      continue;
    }
    h->frame_id = i;
    h->left.setTo(static_cast<uint8_t>(i));
    Frame* raw = h.release();
    while (!pipe.try_push(raw)) {
      std::this_thread::yield();
    }
    ++i;
  }
  consumer.join();
  EXPECT_FALSE(bad.load());
  EXPECT_EQ(pool.available(), pool.capacity());
}

}  // namespace
}  // namespace headtrack::engine
