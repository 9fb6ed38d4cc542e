#include <immintrin.h>

#include "ceiling.hpp"

namespace headtrack::bench {

uint64_t ceiling_sad_avx512(const uint8_t* a, const uint8_t* b, size_t n) {
  __m512i acc[8];
  for (auto& v : acc) v = _mm512_setzero_si512();
  for (size_t i = 0; i < n; i += 512) {
    for (int j = 0; j < 8; ++j) {
      acc[j] = _mm512_add_epi64(
          acc[j], _mm512_sad_epu8(_mm512_load_si512(a + i + 64 * j), _mm512_load_si512(b + i + 64 * j)));
    }
  }
  __m512i s = acc[0];
  for (int j = 1; j < 8; ++j) s = _mm512_add_epi64(s, acc[j]);
  return static_cast<uint64_t>(_mm512_reduce_add_epi64(s));
}

}  // namespace headtrack::bench
