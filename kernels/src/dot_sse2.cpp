// SSE2 Kohonen dot-product kernel (the x86-64 baseline: no extra flags): pmaddwd, eight int16 pairs
// per instruction, four bank vectors per query load.
#include <emmintrin.h>

#include "dot.hpp"

namespace headtrack::kernels::sse2 {
namespace {

struct Ops {
  using Vec = __m128i;
  static constexpr size_t kWidth = 8;
  static Vec zero() { return _mm_setzero_si128(); }
  static Vec madd(Vec acc, const int16_t* q, const int16_t* v) {
    return _mm_add_epi32(acc, _mm_madd_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q)),
                                             _mm_loadu_si128(reinterpret_cast<const __m128i*>(v))));
  }
  static int32_t sum(Vec v) {
    v = _mm_add_epi32(v, _mm_shuffle_epi32(v, 0x4E));
    v = _mm_add_epi32(v, _mm_shuffle_epi32(v, 0xB1));
    return _mm_cvtsi128_si32(v);
  }
  static int32_t rest(const int16_t* q, const int16_t* v, size_t from, size_t len) {
    int32_t d = 0;
    for (size_t j = from; j < len; ++j) d += int32_t{q[j]} * int32_t{v[j]};
    return d;
  }
};

}  // namespace

DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride) {
  return bank_dot_max_by4<Ops>(query, bank, count, len, stride);
}

}  // namespace headtrack::kernels::sse2
