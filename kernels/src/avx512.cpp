// AVX-512BW variants. Compiled with -mavx512f -mavx512bw -mavx512vl (this file only). Tails use masked
// loads and stores, which never touch the bytes their mask excludes.
#include <immintrin.h>

#include <cstring>

#include "generic.hpp"

namespace headtrack::kernels::avx512 {
namespace {

inline __m512i load64(const uint8_t* p) {
  return _mm512_loadu_si512(p);
}
inline __mmask64 first_bytes(size_t n) {
  return n >= 64 ? ~__mmask64{0} : (__mmask64{1} << n) - 1;
}
inline __m512i load_masked(const uint8_t* p, size_t n) {
  return _mm512_maskz_loadu_epi8(first_bytes(n), p);
}

inline uint32_t sad_impl(const uint8_t* a, const uint8_t* b, size_t n) {
  __m512i acc0 = _mm512_setzero_si512(), acc1 = _mm512_setzero_si512();
  __m512i acc2 = _mm512_setzero_si512(), acc3 = _mm512_setzero_si512();
  size_t i = 0;
  for (; i + 256 <= n; i += 256) {
    acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(load64(a + i), load64(b + i)));
    acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(load64(a + i + 64), load64(b + i + 64)));
    acc2 = _mm512_add_epi64(acc2, _mm512_sad_epu8(load64(a + i + 128), load64(b + i + 128)));
    acc3 = _mm512_add_epi64(acc3, _mm512_sad_epu8(load64(a + i + 192), load64(b + i + 192)));
  }
  for (; i + 64 <= n; i += 64) acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(load64(a + i), load64(b + i)));
  if (i < n) {
    acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(load_masked(a + i, n - i), load_masked(b + i, n - i)));
  }
  const __m512i acc = _mm512_add_epi64(_mm512_add_epi64(acc0, acc1), _mm512_add_epi64(acc2, acc3));
  return static_cast<uint32_t>(_mm512_reduce_add_epi64(acc));
}

inline uint32_t sum_impl(const uint8_t* a, size_t n) {
  const __m512i zero = _mm512_setzero_si512();
  __m512i acc0 = zero, acc1 = zero;
  size_t i = 0;
  for (; i + 128 <= n; i += 128) {
    acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(load64(a + i), zero));
    acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(load64(a + i + 64), zero));
  }
  for (; i + 64 <= n; i += 64) acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(load64(a + i), zero));
  if (i < n) acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(load_masked(a + i, n - i), zero));
  return static_cast<uint32_t>(_mm512_reduce_add_epi64(_mm512_add_epi64(acc0, acc1)));
}

void sad4_impl(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]) {
  __m512i acc0 = _mm512_setzero_si512(), acc1 = _mm512_setzero_si512();
  __m512i acc2 = _mm512_setzero_si512(), acc3 = _mm512_setzero_si512();
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    const __m512i x = load64(q + i);
    acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(x, load64(v[0] + i)));
    acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(x, load64(v[1] + i)));
    acc2 = _mm512_add_epi64(acc2, _mm512_sad_epu8(x, load64(v[2] + i)));
    acc3 = _mm512_add_epi64(acc3, _mm512_sad_epu8(x, load64(v[3] + i)));
  }
  if (i < n) {
    const __mmask64 m = first_bytes(n - i);
    const __m512i x = _mm512_maskz_loadu_epi8(m, q + i);
    acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(x, _mm512_maskz_loadu_epi8(m, v[0] + i)));
    acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(x, _mm512_maskz_loadu_epi8(m, v[1] + i)));
    acc2 = _mm512_add_epi64(acc2, _mm512_sad_epu8(x, _mm512_maskz_loadu_epi8(m, v[2] + i)));
    acc3 = _mm512_add_epi64(acc3, _mm512_sad_epu8(x, _mm512_maskz_loadu_epi8(m, v[3] + i)));
  }
  out[0] = static_cast<uint32_t>(_mm512_reduce_add_epi64(acc0));
  out[1] = static_cast<uint32_t>(_mm512_reduce_add_epi64(acc1));
  out[2] = static_cast<uint32_t>(_mm512_reduce_add_epi64(acc2));
  out[3] = static_cast<uint32_t>(_mm512_reduce_add_epi64(acc3));
}

// One 64-byte load per block; the last block with a masked load (zeros add nothing).
inline void block_sums_impl(const uint8_t* v, size_t n, uint16_t* out) {
  const __m512i zero = _mm512_setzero_si512();
  size_t k = 0;
  for (; (k + 1) * kSumBlock <= n; ++k)
    out[k] = static_cast<uint16_t>(_mm512_reduce_add_epi64(_mm512_sad_epu8(load64(v + k * kSumBlock), zero)));
  if (k * kSumBlock < n) {
    const __m512i last = load_masked(v + k * kSumBlock, n - k * kSumBlock);
    out[k] = static_cast<uint16_t>(_mm512_reduce_add_epi64(_mm512_sad_epu8(last, zero)));
  }
}

// |a - b| of block sums (at most 16,320: signed 16-bit) summed in 32-bit lanes, 32 at a time; the tail
// with masked loads (zeros on both sides add nothing).
inline uint32_t block_bound_impl(const uint16_t* a, const uint16_t* b, size_t n) {
  const __m512i ones = _mm512_set1_epi16(1);
  __m512i acc = _mm512_setzero_si512();
  const auto add = [&](__m512i x, __m512i y) {
    acc = _mm512_add_epi32(
        acc, _mm512_madd_epi16(_mm512_sub_epi16(_mm512_max_epu16(x, y), _mm512_min_epu16(x, y)), ones));
  };
  size_t k = 0;
  for (; k + 32 <= n; k += 32) add(_mm512_loadu_si512(a + k), _mm512_loadu_si512(b + k));
  if (k < n) {
    const __mmask32 m = (__mmask32{1} << (n - k)) - 1;
    add(_mm512_maskz_loadu_epi16(m, a + k), _mm512_maskz_loadu_epi16(m, b + k));
  }
  return static_cast<uint32_t>(_mm512_reduce_add_epi32(acc));
}

struct Ops {
  static uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) { return sad_impl(a, b, n); }
  static uint32_t sum(const uint8_t* a, size_t n) { return sum_impl(a, n); }
  static void sad4(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]) {
    sad4_impl(q, v, n, out);
  }
  static void block_sums(const uint8_t* v, size_t n, uint16_t* out) { block_sums_impl(v, n, out); }
  static uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n) {
    return block_bound_impl(a, b, n);
  }
};

}  // namespace

uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) {
  return sad_impl(a, b, n);
}

void block_sums(const uint8_t* v, size_t n, uint16_t* out) {
  block_sums_impl(v, n, out);
}

Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound) {
  return generic::bank_winner<Ops>(query, bank, bound);
}

void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  generic::bank_sads<Ops>(query, bank, out);
}

// One masked row load per 64 columns; the accumulator lives across rows.
uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w, int h) {
  __m512i acc0 = _mm512_setzero_si512(), acc1 = _mm512_setzero_si512();
  const auto uw = static_cast<size_t>(w);
  const size_t full = uw & ~size_t{63};
  const __mmask64 tail = first_bytes(uw - full);
  for (int y = 0; y < h; ++y, a += a_stride, b += b_stride) {
    for (size_t x = 0; x < full; x += 64)
      acc0 = _mm512_add_epi64(acc0, _mm512_sad_epu8(load64(a + x), load64(b + x)));
    if (full < uw) {
      acc1 = _mm512_add_epi64(acc1, _mm512_sad_epu8(_mm512_maskz_loadu_epi8(tail, a + full),
                                                    _mm512_maskz_loadu_epi8(tail, b + full)));
    }
  }
  return static_cast<uint32_t>(_mm512_reduce_add_epi64(_mm512_add_epi64(acc0, acc1)));
}

// Not an AVX-512 kernel of its own: AVX-512BW has no wider mpsadbw, and the AVX2 run is used.
void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, int h,
             int n, uint32_t* out) {
  avx2::sad_run(ref, ref_stride, tgt, tgt_stride, w, h, n, out);
}

// 64 pixels per iteration in two halves; the tail with masks.
void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n) {
  const __m512i max255 = _mm512_set1_epi16(255);
  auto half = [&](__m256i d8, __m512i g) {
    const __m512i d = _mm512_slli_epi16(_mm512_cvtepu8_epi16(d8), 8);
    return _mm512_cvtepi16_epi8(_mm512_min_epu16(_mm512_mulhi_epu16(d, g), max255));
  };
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    const __m512i d = _mm512_subs_epu8(load64(in + i), load64(black + i));
    const __m256i lo = half(_mm512_castsi512_si256(d), _mm512_loadu_si512(gain + i));
    const __m256i hi = half(_mm512_extracti64x4_epi64(d, 1), _mm512_loadu_si512(gain + i + 32));
    _mm512_storeu_si512(out + i, _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1));
  }
  for (; i < n; i += 32) {
    const size_t m = n - i < 32 ? n - i : 32;
    const __mmask32 mask = m >= 32 ? ~__mmask32{0} : (__mmask32{1} << m) - 1;
    const __m256i d =
        _mm256_subs_epu8(_mm256_maskz_loadu_epi8(mask, in + i), _mm256_maskz_loadu_epi8(mask, black + i));
    _mm256_mask_storeu_epi8(out + i, mask, half(d, _mm512_maskz_loadu_epi16(mask, gain + i)));
  }
}

uint32_t som_update(float* w, const uint8_t* x, float rate, size_t n, uint8_t* bytes) {
  // Sixteen weights at a time; the explicitly rounded forms are never contracted into a fused
  // multiply-add, whatever the flags, so the bits are the reference's.
  constexpr int kRound = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
  const __m512 vr = _mm512_set1_ps(rate), half = _mm512_set1_ps(0.5f);
  const __m512 lo = _mm512_setzero_ps(), hi = _mm512_set1_ps(255.f);
  __m512i acc = _mm512_setzero_si512();
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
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
  const auto head = static_cast<uint32_t>(_mm512_reduce_add_epi32(acc));
  return head + (i < n ? ref::som_update(w + i, x + i, rate, n - i, bytes + i) : 0u);
}

// Window row j broadcast to all eight lanes, against one 64-byte load of chunk j of eight vectors: one
// vpsadbw gives chunk j's SAD for each of the eight vectors in its lanes, eight of them the eight totals.
// Two windows per pass share the bank's loads; the 16-bit minimum keeps the lanes' low words (the high
// words are zero).
void screen_row(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank, size_t groups,
                uint16_t* out) {
  __m512i mk[8];
  for (size_t j = 0; j < 8; ++j) {
    uint64_t m;
    std::memcpy(&m, mask + 8 * j, 8);
    mk[j] = _mm512_set1_epi64(static_cast<long long>(m));
  }
  const auto window = [&](size_t i, __m512i q[8]) {
    for (size_t j = 0; j < 8; ++j) {
      uint64_t v;
      std::memcpy(&v, rows[j] + i, 8);
      q[j] = _mm512_and_si512(_mm512_set1_epi64(static_cast<long long>(v)), mk[j]);
    }
  };
  const auto finish = [](__m512i best) { return static_cast<uint16_t>(_mm512_reduce_min_epu64(best)); };
  size_t i = 0;
  for (; i + 2 <= n; i += 2) {
    __m512i a[8], b[8];
    window(i, a);
    window(i + 1, b);
    __m512i best_a = _mm512_set1_epi64(0xffff), best_b = best_a;
    for (size_t g = 0; g < groups; ++g) {
      const uint8_t* grp = bank + g * kScreenGroupBytes;
      __m512i v = load64(grp);
      __m512i sa = _mm512_sad_epu8(a[0], v), sb = _mm512_sad_epu8(b[0], v);
      for (size_t j = 1; j < 8; ++j) {
        v = load64(grp + 64 * j);
        sa = _mm512_add_epi64(sa, _mm512_sad_epu8(a[j], v));
        sb = _mm512_add_epi64(sb, _mm512_sad_epu8(b[j], v));
      }
      best_a = _mm512_min_epu16(best_a, sa);
      best_b = _mm512_min_epu16(best_b, sb);
    }
    out[i] = finish(best_a);
    out[i + 1] = finish(best_b);
  }
  for (; i < n; ++i) {
    __m512i a[8];
    window(i, a);
    __m512i best = _mm512_set1_epi64(0xffff);
    for (size_t g = 0; g < groups; ++g) {
      const uint8_t* grp = bank + g * kScreenGroupBytes;
      __m512i s = _mm512_sad_epu8(a[0], load64(grp));
      for (size_t j = 1; j < 8; ++j) s = _mm512_add_epi64(s, _mm512_sad_epu8(a[j], load64(grp + 64 * j)));
      best = _mm512_min_epu16(best, s);
    }
    out[i] = finish(best);
  }
}

}  // namespace headtrack::kernels::avx512
