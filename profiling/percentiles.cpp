#include "profiling/percentiles.hpp"

#include <algorithm>
#include <cassert>

namespace headtrack::profiling {

int64_t percentile_sorted(std::span<const int64_t> sorted, int per_mille) {
  assert(!sorted.empty() && per_mille >= 0 && per_mille <= 1000);
  const std::size_t n = sorted.size();
  // rank = ceil(per_mille * n / 1000), at least 1.
  std::size_t rank = (static_cast<std::size_t>(per_mille) * n + 999) / 1000;
  rank = std::clamp<std::size_t>(rank, 1, n);
  return sorted[rank - 1];
}

Summary summarize(std::vector<int64_t> values) {
  Summary s;
  if (values.empty()) {
    return s;
  }
  std::sort(values.begin(), values.end());
  s.count = values.size();
  s.min = values.front();
  s.p50 = percentile_sorted(values, 500);
  s.p90 = percentile_sorted(values, 900);
  s.p99 = percentile_sorted(values, 990);
  s.p999 = percentile_sorted(values, 999);
  s.max = values.back();
  double sum = 0;
  for (const int64_t v : values) {
    sum += static_cast<double>(v);
  }
  s.mean = sum / static_cast<double>(values.size());
  return s;
}

}  // namespace headtrack::profiling
