// Google Benchmark program for the kernels: `bench_kernels --benchmark_repetitions=5` and every other
// Google Benchmark flag. `headtrack bench-kernels` runs the same benchmarks and prints the ratio table.
#include <benchmark/benchmark.h>

#include "kernel_benchmarks.hpp"

int main(int argc, char** argv) {
  headtrack::bench::register_kernel_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
