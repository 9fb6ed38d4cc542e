#include "net/som_update.hpp"

#include <immintrin.h>

#include <algorithm>

// Built with -ffp-contract=off (stages/net/CMakeLists.txt): a fused multiply-add would round once
// where the reference rounds twice, and the variants would train different maps.

namespace headtrack::net {
namespace {

uint32_t update_scalar(float* w, const uint8_t* x, float rate, size_t begin, size_t len, uint8_t* bytes) {
  uint32_t sum = 0;
  for (size_t i = begin; i < len; ++i) {
    w[i] += rate * (static_cast<float>(x[i]) - w[i]);
    bytes[i] = weight_to_byte(w[i]);
    sum += bytes[i];
  }
  return sum;
}

__attribute__((target("avx2"))) uint32_t update_avx2(float* w, const uint8_t* x, float rate, size_t len,
                                                     uint8_t* bytes) {
  const __m256 vr = _mm256_set1_ps(rate), half = _mm256_set1_ps(0.5f);
  const __m256 lo = _mm256_setzero_ps(), hi = _mm256_set1_ps(255.f);
  __m256i acc = _mm256_setzero_si256();
  size_t i = 0;
  for (; i + 8 <= len; i += 8) {
    const __m128i xb = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(x + i));
    const __m256 xf = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(xb));
    const __m256 wv = _mm256_loadu_ps(w + i);
    const __m256 wn = _mm256_add_ps(wv, _mm256_mul_ps(vr, _mm256_sub_ps(xf, wv)));
    _mm256_storeu_ps(w + i, wn);
    const __m256i b = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(_mm256_add_ps(wn, half), lo), hi));
    acc = _mm256_add_epi32(acc, b);
    // 8 int32 in [0, 255] -> 8 bytes.
    const __m128i b16 = _mm_packus_epi32(_mm256_castsi256_si128(b), _mm256_extracti128_si256(b, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(bytes + i), _mm_packus_epi16(b16, b16));
  }
  __m128i s = _mm_add_epi32(_mm256_castsi256_si128(acc), _mm256_extracti128_si256(acc, 1));
  s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0x4E));
  s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0xB1));
  return static_cast<uint32_t>(_mm_cvtsi128_si32(s)) + update_scalar(w, x, rate, i, len, bytes);
}

__attribute__((target("avx512f,avx512bw"))) uint32_t update_avx512(float* w, const uint8_t* x, float rate,
                                                                   size_t len, uint8_t* bytes) {
  // The explicitly rounded forms are never contracted into a fused multiply-add, whatever the flags.
  constexpr int kRound = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
  const __m512 vr = _mm512_set1_ps(rate), half = _mm512_set1_ps(0.5f);
  const __m512 lo = _mm512_setzero_ps(), hi = _mm512_set1_ps(255.f);
  __m512i acc = _mm512_setzero_si512();
  size_t i = 0;
  for (; i + 16 <= len; i += 16) {
    const __m128i xb = _mm_loadu_si128(reinterpret_cast<const __m128i*>(x + i));
    const __m512 xf = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(xb));
    const __m512 wv = _mm512_loadu_ps(w + i);
    const __m512 d = _mm512_sub_round_ps(xf, wv, kRound);
    const __m512 wn = _mm512_add_round_ps(wv, _mm512_mul_round_ps(vr, d, kRound), kRound);
    _mm512_storeu_ps(w + i, wn);
    const __m512 r = _mm512_add_round_ps(wn, half, kRound);
    const __m512i b = _mm512_cvttps_epi32(_mm512_min_ps(_mm512_max_ps(r, lo), hi));
    acc = _mm512_add_epi32(acc, b);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(bytes + i), _mm512_cvtepi32_epi8(b));
  }
  return static_cast<uint32_t>(_mm512_reduce_add_epi32(acc)) + update_scalar(w, x, rate, i, len, bytes);
}

}  // namespace

uint32_t som_update(float* w, const uint8_t* x, float rate, size_t len, uint8_t* bytes,
                    kernels::CpuLevel level) {
  const kernels::CpuLevel l = std::min(level, kernels::hardware_level());
  if (l >= kernels::CpuLevel::kAvx512) return update_avx512(w, x, rate, len, bytes);
  if (l >= kernels::CpuLevel::kAvx2) return update_avx2(w, x, rate, len, bytes);
  return update_scalar(w, x, rate, 0, len, bytes);
}

}  // namespace headtrack::net
