// Runs registered Google Benchmark programs and turns their medians into the table of ratios that
// `headtrack bench-kernels` prints and bench/RESULTS.md keeps.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace headtrack::bench {

struct Measurement {
  std::string kernel;   // before the '/'
  std::string variant;  // after it: scalar sse2 avx2 avx512 opencv ...
  double ns_per_call = 0;
  double bytes_per_second = 0;
  std::string error;  // set when the benchmark refused to time (result check failed)
};

struct RunOptions {
  int repetitions = 5;
  double min_time_s = 0.05;
  std::string filter;    // a Google Benchmark regex; empty runs all
  bool progress = true;  // one line per benchmark on stderr
};

// Runs every registered benchmark with the options; returns the median of the repetitions of each.
std::vector<Measurement> run_benchmarks(const RunOptions& options);

// The ratio table in Markdown: per kernel and variant, time per call, GB/s, speed against the scalar
// reference and OpenCV of the same kernel, and the fraction of the best streaming ceiling.
std::string ratio_table(const std::vector<Measurement>& ms);

}  // namespace headtrack::bench
