// AVX-512BW Kohonen dot-product kernel (this file only is compiled with -mavx512bw): vpmaddwd on zmm,
// 32 int16 pairs per instruction, four bank vectors per query load; the tail by a masked load, which
// reads none of the values its mask excludes.
#include <immintrin.h>

#include "dot.hpp"

namespace headtrack::kernels::avx512 {
namespace {

inline __m512i load(const int16_t* p) {
  return _mm512_loadu_si512(p);
}
inline __m512i load_masked(const int16_t* p, __mmask32 m) {
  return _mm512_maskz_loadu_epi16(m, p);
}

}  // namespace

DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride) {
  DotWinner best;
  size_t i = 0;
  const size_t body = len & ~size_t{31};
  const size_t rest = len - body;
  const __mmask32 tail = rest == 0 ? 0 : static_cast<__mmask32>((uint64_t{1} << rest) - 1);
  const __m512i xt = load_masked(query + body, tail);
  for (; i + 4 <= count; i += 4) {
    const int16_t* v[4] = {bank + i * stride, bank + (i + 1) * stride, bank + (i + 2) * stride,
                           bank + (i + 3) * stride};
    __m512i a0 = _mm512_setzero_si512(), a1 = _mm512_setzero_si512(), a2 = _mm512_setzero_si512(),
            a3 = _mm512_setzero_si512();
    for (size_t j = 0; j < body; j += 32) {
      const __m512i x = load(query + j);
      a0 = _mm512_add_epi32(a0, _mm512_madd_epi16(x, load(v[0] + j)));
      a1 = _mm512_add_epi32(a1, _mm512_madd_epi16(x, load(v[1] + j)));
      a2 = _mm512_add_epi32(a2, _mm512_madd_epi16(x, load(v[2] + j)));
      a3 = _mm512_add_epi32(a3, _mm512_madd_epi16(x, load(v[3] + j)));
    }
    if (rest != 0) {
      a0 = _mm512_add_epi32(a0, _mm512_madd_epi16(xt, load_masked(v[0] + body, tail)));
      a1 = _mm512_add_epi32(a1, _mm512_madd_epi16(xt, load_masked(v[1] + body, tail)));
      a2 = _mm512_add_epi32(a2, _mm512_madd_epi16(xt, load_masked(v[2] + body, tail)));
      a3 = _mm512_add_epi32(a3, _mm512_madd_epi16(xt, load_masked(v[3] + body, tail)));
    }
    const int32_t d[4] = {_mm512_reduce_add_epi32(a0), _mm512_reduce_add_epi32(a1),
                          _mm512_reduce_add_epi32(a2), _mm512_reduce_add_epi32(a3)};
    take_best4(best, i, d);
  }
  for (; i < count; ++i) {
    const int16_t* v = bank + i * stride;
    __m512i a = _mm512_setzero_si512();
    for (size_t j = 0; j < body; j += 32)
      a = _mm512_add_epi32(a, _mm512_madd_epi16(load(query + j), load(v + j)));
    if (rest != 0) a = _mm512_add_epi32(a, _mm512_madd_epi16(xt, load_masked(v + body, tail)));
    const int32_t d = _mm512_reduce_add_epi32(a);
    if (best.index == UINT32_MAX || d > best.dot) best = {static_cast<uint32_t>(i), d};
  }
  return best;
}

}  // namespace headtrack::kernels::avx512
