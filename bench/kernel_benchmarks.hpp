// The kernel microbenchmarks, registered explicitly so that both bench/bench_kernels and
// `headtrack bench-kernels` run the same code. Names are KERNEL/VARIANT.
#pragma once

namespace headtrack::bench {

// Registers every kernel benchmark for every variant the CPU can run, OpenCV equivalents and the
// streaming ceiling. Each benchmark checks its result against the scalar reference before timing.
void register_kernel_benchmarks();

}  // namespace headtrack::bench
