// Latency distributions: nearest-rank percentiles over integer nanoseconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace headtrack::profiling {

// The nearest-rank percentile of `sorted` (ascending, not empty): the smallest value v of the sample
// such that at least per_mille/1000 of the values are <= v. per_mille 500 is the median, 999 is p99.9,
// 1000 the maximum. Integer arithmetic, so p99.9 of 1000 values is exactly the 999th.
int64_t percentile_sorted(std::span<const int64_t> sorted, int per_mille);

struct Summary {
  std::size_t count = 0;  // 0: no values, the other fields are 0
  int64_t min = 0;
  int64_t p50 = 0;
  int64_t p90 = 0;
  int64_t p99 = 0;
  int64_t p999 = 0;
  int64_t max = 0;
  double mean = 0;
};

// Sorts its copy of the values.
Summary summarize(std::vector<int64_t> values);

}  // namespace headtrack::profiling
