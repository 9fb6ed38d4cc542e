// The inner step of Kohonen SOM training (thesis eq. 6.6), for net::train_som: one weight vector moved
// towards a training vector, and its bytes for the winner search rewritten in the same pass.
//   w[i] = w[i] + rate * (x[i] - w[i])            in float: a multiply, then an add, never fused
//   bytes[i] = trunc(clamp(w[i] + 0.5, 0, 255))   the weight rounded to a byte
// Every level gives the same bits as the scalar reference (kernels::SomUpdateFn: the kernels are compiled
// without contraction of multiply-adds, and the wide variants do the same operations in the same order),
// so a seed trains the same map on any machine.
#pragma once

#include <cstddef>
#include <cstdint>

#include "headtrack/kernels/cpu.hpp"
#include "headtrack/kernels/kernels.hpp"

namespace headtrack::net {

// Updates w (len floats) and writes bytes (len); returns the sum of the bytes. `level` picks the
// variant (clamped to what the hardware runs): scalar/sse2 share the portable loop, then AVX2, AVX-512.
uint32_t som_update(float* w, const uint8_t* x, float rate, size_t len, uint8_t* bytes,
                    kernels::CpuLevel level = kernels::active_level());

// The weight rounded to a byte, as above (weights stay in [0, 255]: each update is a convex
// combination of a weight and a byte, but the clamp keeps any float safe).
using kernels::weight_to_byte;

}  // namespace headtrack::net
