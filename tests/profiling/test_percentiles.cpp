#include "profiling/percentiles.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "support/test_support.hpp"

namespace headtrack::profiling {
namespace {

// The definition, computed the slow way: the smallest value v of the sample such that at least
// per_mille/1000 of the values are <= v.
int64_t brute_force(const std::vector<int64_t>& values, int per_mille) {
  const auto n = static_cast<long long>(values.size());
  int64_t best = 0;
  bool found = false;
  for (const int64_t v : values) {
    const auto at_most = static_cast<long long>(
        std::count_if(values.begin(), values.end(), [v](int64_t x) { return x <= v; }));
    if (at_most * 1000 >= static_cast<long long>(per_mille) * n && (!found || v < best)) {
      best = v;
      found = true;
    }
  }
  return best;
}

TEST(Percentiles, MatchBruteForceOnRandomSamples) {
  std::mt19937_64 rng(test::seed());
  for (int trial = 0; trial < 40; ++trial) {
    const auto n = std::uniform_int_distribution<int>(1, 400)(rng);
    // Few distinct values in some trials, so that ties are exercised.
    const int64_t range = trial % 3 == 0 ? 5 : 1000000;
    std::uniform_int_distribution<int64_t> value(-range / 10, range);
    std::vector<int64_t> v(static_cast<std::size_t>(n));
    for (auto& x : v) {
      x = value(rng);
    }
    auto sorted = v;
    std::sort(sorted.begin(), sorted.end());
    for (const int q : {0, 1, 100, 500, 900, 990, 999, 1000}) {
      ASSERT_EQ(percentile_sorted(sorted, q), brute_force(v, q)) << "n " << n << " per mille " << q;
    }
    const Summary s = summarize(v);
    EXPECT_EQ(s.count, v.size());
    EXPECT_EQ(s.p50, brute_force(v, 500));
    EXPECT_EQ(s.p90, brute_force(v, 900));
    EXPECT_EQ(s.p99, brute_force(v, 990));
    EXPECT_EQ(s.p999, brute_force(v, 999));
    EXPECT_EQ(s.max, sorted.back());
    EXPECT_EQ(s.min, sorted.front());
  }
}

TEST(Percentiles, ExactRanksOnOneToAThousand) {
  std::vector<int64_t> v(1000);
  for (int i = 0; i < 1000; ++i) {
    v[static_cast<std::size_t>(i)] = 1000 - i;  // unsorted input
  }
  const Summary s = summarize(v);
  EXPECT_EQ(s.p50, 500);
  EXPECT_EQ(s.p90, 900);
  EXPECT_EQ(s.p99, 990);
  EXPECT_EQ(s.p999, 999);
  EXPECT_EQ(s.max, 1000);
  EXPECT_DOUBLE_EQ(s.mean, 500.5);
}

TEST(Percentiles, SmallSamples) {
  const Summary one = summarize({42});
  EXPECT_EQ(one.p50, 42);
  EXPECT_EQ(one.p999, 42);
  const Summary two = summarize({10, 20});
  EXPECT_EQ(two.p50, 10);
  EXPECT_EQ(two.p90, 20);
  EXPECT_EQ(summarize({}).count, 0u);
}

}  // namespace
}  // namespace headtrack::profiling
