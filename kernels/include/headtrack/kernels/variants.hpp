// Every variant of every kernel, for tests and benchmarks. The program itself uses table_for().
#pragma once

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::kernels {

// The variants written for exactly this level: a null pointer where the level has no variant of its own
// for a kernel. Not clamped to the hardware: call only for levels <= hardware_level().
const Table& variants_of(CpuLevel level);

}  // namespace headtrack::kernels
