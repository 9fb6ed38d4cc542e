// AVX2 Kohonen dot-product kernel (this file only is compiled with -mavx2): vpmaddwd, sixteen int16
// pairs per instruction, four bank vectors per query load; the last 8-15 values with SSE2's width.
#include <immintrin.h>

#include "dot.hpp"

namespace headtrack::kernels::avx2 {
namespace {

inline __m128i load8(const int16_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

struct Ops {
  using Vec = __m256i;
  static constexpr size_t kWidth = 16;
  static Vec zero() { return _mm256_setzero_si256(); }
  static Vec madd(Vec acc, const int16_t* q, const int16_t* v) {
    return _mm256_add_epi32(acc, _mm256_madd_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(q)),
                                                   _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v))));
  }
  static int32_t sum(Vec v) {
    __m128i s = _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0x4E));
    s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0xB1));
    return _mm_cvtsi128_si32(s);
  }
  // 8 at a time, then one by one.
  static int32_t rest(const int16_t* q, const int16_t* v, size_t from, size_t len) {
    __m128i a = _mm_setzero_si128();
    size_t j = from;
    for (; j + 8 <= len; j += 8) a = _mm_add_epi32(a, _mm_madd_epi16(load8(q + j), load8(v + j)));
    a = _mm_add_epi32(a, _mm_shuffle_epi32(a, 0x4E));
    a = _mm_add_epi32(a, _mm_shuffle_epi32(a, 0xB1));
    int32_t d = _mm_cvtsi128_si32(a);
    for (; j < len; ++j) d += int32_t{q[j]} * int32_t{v[j]};
    return d;
  }
};

}  // namespace

DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride) {
  return bank_dot_max_by4<Ops>(query, bank, count, len, stride);
}

}  // namespace headtrack::kernels::avx2
