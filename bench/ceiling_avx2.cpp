#include <immintrin.h>

#include "ceiling.hpp"

namespace headtrack::bench {

uint64_t ceiling_sad_avx2(const uint8_t* a, const uint8_t* b, size_t n) {
  __m256i acc[8];
  for (auto& v : acc) v = _mm256_setzero_si256();
  for (size_t i = 0; i < n; i += 256) {
    for (int j = 0; j < 8; ++j) {
      const auto* pa = reinterpret_cast<const __m256i*>(a + i + 32 * j);
      const auto* pb = reinterpret_cast<const __m256i*>(b + i + 32 * j);
      acc[j] = _mm256_add_epi64(acc[j], _mm256_sad_epu8(_mm256_load_si256(pa), _mm256_load_si256(pb)));
    }
  }
  __m256i s = acc[0];
  for (int j = 1; j < 8; ++j) s = _mm256_add_epi64(s, acc[j]);
  alignas(32) uint64_t lanes[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), s);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3];
}

}  // namespace headtrack::bench
