#include "engine/core/bounded_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace headtrack::engine {
namespace {

TEST(BoundedQueue, CapacityIsRoundedUpToAPowerOfTwo) {
  EXPECT_EQ(BoundedQueue<int>(0).capacity(), 2u);
  EXPECT_EQ(BoundedQueue<int>(5).capacity(), 8u);
  EXPECT_EQ(BoundedQueue<int>(8).capacity(), 8u);
}

TEST(BoundedQueue, FifoFullAndEmpty) {
  BoundedQueue<int> q(4);
  int v = -1;
  EXPECT_FALSE(q.try_pop(v));
  EXPECT_EQ(v, -1);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(q.try_push(i));
  }
  EXPECT_FALSE(q.try_push(99)) << "a full queue refuses, never overwrites";
  EXPECT_EQ(q.size_approx(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.try_pop(v));
}

TEST(BoundedQueue, WrapsAroundManyLaps) {
  BoundedQueue<int> q(4);
  int next_in = 0;
  int next_out = 0;
  for (int lap = 0; lap < 1000; ++lap) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(q.try_push(next_in++));
    }
    for (int k = 0; k < 3; ++k) {
      int v = 0;
      ASSERT_TRUE(q.try_pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
}

// Several producers and consumers at once: every value comes out exactly once, and each consumer sees
// each producer's values in the order they were pushed. Run under ThreadSanitizer in CI.
TEST(BoundedQueue, ManyProducersManyConsumers) {
  constexpr int kProducers = 3;
  constexpr int kConsumers = 2;
  constexpr int kPerProducer = 5000;
  struct Item {
    int producer;
    int seq;
  };
  BoundedQueue<Item> q(64);
  std::atomic<int> consumed{0};
  std::vector<std::vector<int>> seen(kProducers, std::vector<int>(kPerProducer, 0));
  std::vector<std::vector<Item>> per_consumer(kConsumers);
  std::vector<std::thread> threads;
  for (int p = 0; p < kProducers; ++p) {
    threads.emplace_back([&q, p] {
      for (int i = 0; i < kPerProducer; ++i) {
        while (!q.try_push(Item{p, i})) {
          std::this_thread::yield();
        }
      }
    });
  }
  for (int c = 0; c < kConsumers; ++c) {
    threads.emplace_back([&, c] {
      Item it{};
      while (consumed.load(std::memory_order_relaxed) < kProducers * kPerProducer) {
        if (q.try_pop(it)) {
          per_consumer[c].push_back(it);
          consumed.fetch_add(1, std::memory_order_relaxed);
        } else {
          std::this_thread::yield();
        }
      }
    });
  }
  for (auto& t : threads) {
    t.join();
  }
  for (int c = 0; c < kConsumers; ++c) {
    std::vector<int> last(kProducers, -1);
    for (const Item& it : per_consumer[c]) {
      ASSERT_GT(it.seq, last[it.producer])
          << "consumer " << c << " saw producer " << it.producer << " out of order";
      last[it.producer] = it.seq;
      ++seen[it.producer][it.seq];
    }
  }
  for (int p = 0; p < kProducers; ++p) {
    for (int i = 0; i < kPerProducer; ++i) {
      ASSERT_EQ(seen[p][i], 1) << "producer " << p << " value " << i;
    }
  }
}

}  // namespace
}  // namespace headtrack::engine
