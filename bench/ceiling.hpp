// The streaming SAD ceiling: the best loop this machine can run over L1-resident data, measured in the
// same run as the kernels so that each kernel can be given as a fraction of it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace headtrack::bench {

// SAD of a and b over n bytes (n a multiple of 512), as fast as the ISA allows: no tails, no checks.
uint64_t ceiling_sad_avx2(const uint8_t* a, const uint8_t* b, size_t n);
uint64_t ceiling_sad_avx512(const uint8_t* a, const uint8_t* b, size_t n);

}  // namespace headtrack::bench
