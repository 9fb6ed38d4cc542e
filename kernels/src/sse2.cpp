// SSE2 variants (the x86-64 baseline: this file gets no extra flags).
#include <emmintrin.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "generic.hpp"

namespace headtrack::kernels::sse2 {
namespace {

inline __m128i load16(const uint8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}
inline __m128i load8(const uint8_t* p) {
  return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
}
inline void store16(uint8_t* p, __m128i v) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), v);
}
inline void store8(uint8_t* p, __m128i v) {
  _mm_storel_epi64(reinterpret_cast<__m128i*>(p), v);
}

inline uint64_t hsum64(__m128i v) {
  return static_cast<uint64_t>(_mm_cvtsi128_si64(v)) +
         static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(v, v)));
}

inline uint32_t sad_impl(const uint8_t* a, const uint8_t* b, size_t n) {
  __m128i acc0 = _mm_setzero_si128(), acc1 = _mm_setzero_si128();
  __m128i acc2 = _mm_setzero_si128(), acc3 = _mm_setzero_si128();
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + i), load16(b + i)));
    acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(load16(a + i + 16), load16(b + i + 16)));
    acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(load16(a + i + 32), load16(b + i + 32)));
    acc3 = _mm_add_epi64(acc3, _mm_sad_epu8(load16(a + i + 48), load16(b + i + 48)));
  }
  for (; i + 16 <= n; i += 16) acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + i), load16(b + i)));
  if (i + 8 <= n) {
    acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(load8(a + i), load8(b + i)));
    i += 8;
  }
  uint64_t sum = hsum64(_mm_add_epi64(_mm_add_epi64(acc0, acc1), _mm_add_epi64(acc2, acc3)));
  for (; i < n; ++i) sum += static_cast<uint64_t>(std::abs(int{a[i]} - int{b[i]}));
  return static_cast<uint32_t>(sum);
}

inline uint32_t sum_impl(const uint8_t* a, size_t n) {
  const __m128i zero = _mm_setzero_si128();
  __m128i acc0 = zero, acc1 = zero;
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + i), zero));
    acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(load16(a + i + 16), zero));
  }
  for (; i + 16 <= n; i += 16) acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + i), zero));
  uint64_t sum = hsum64(_mm_add_epi64(acc0, acc1));
  for (; i < n; ++i) sum += a[i];
  return static_cast<uint32_t>(sum);
}

void sad4_impl(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]) {
  __m128i acc0 = _mm_setzero_si128(), acc1 = _mm_setzero_si128();
  __m128i acc2 = _mm_setzero_si128(), acc3 = _mm_setzero_si128();
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m128i x = load16(q + i);
    acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(x, load16(v[0] + i)));
    acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(x, load16(v[1] + i)));
    acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(x, load16(v[2] + i)));
    acc3 = _mm_add_epi64(acc3, _mm_sad_epu8(x, load16(v[3] + i)));
  }
  out[0] = static_cast<uint32_t>(hsum64(acc0)) + sad_impl(q + i, v[0] + i, n - i);
  out[1] = static_cast<uint32_t>(hsum64(acc1)) + sad_impl(q + i, v[1] + i, n - i);
  out[2] = static_cast<uint32_t>(hsum64(acc2)) + sad_impl(q + i, v[2] + i, n - i);
  out[3] = static_cast<uint32_t>(hsum64(acc3)) + sad_impl(q + i, v[3] + i, n - i);
}

inline void block_sums_impl(const uint8_t* v, size_t n, uint16_t* out) {
  const __m128i zero = _mm_setzero_si128();
  size_t k = 0;
  for (; (k + 1) * kSumBlock <= n; ++k) {
    const uint8_t* p = v + k * kSumBlock;
    const __m128i a = _mm_add_epi64(_mm_sad_epu8(load16(p), zero), _mm_sad_epu8(load16(p + 16), zero));
    const __m128i b = _mm_add_epi64(_mm_sad_epu8(load16(p + 32), zero), _mm_sad_epu8(load16(p + 48), zero));
    out[k] = static_cast<uint16_t>(hsum64(_mm_add_epi64(a, b)));
  }
  if (k * kSumBlock < n) out[k] = static_cast<uint16_t>(sum_impl(v + k * kSumBlock, n - k * kSumBlock));
}

// |a - b| of block sums (at most 64 * 255 = 16,320: a signed 16-bit value) summed in 32-bit lanes.
inline uint32_t block_bound_impl(const uint16_t* a, const uint16_t* b, size_t n) {
  const __m128i ones = _mm_set1_epi16(1);
  __m128i acc = _mm_setzero_si128();
  size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + k));
    const __m128i y = _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + k));
    acc = _mm_add_epi32(acc, _mm_madd_epi16(_mm_or_si128(_mm_subs_epu16(x, y), _mm_subs_epu16(y, x)), ones));
  }
  acc = _mm_add_epi32(acc, _mm_shuffle_epi32(acc, 0x4e));
  acc = _mm_add_epi32(acc, _mm_shuffle_epi32(acc, 0xb1));
  auto s = static_cast<uint32_t>(_mm_cvtsi128_si32(acc));
  for (; k < n; ++k) s += static_cast<uint32_t>(a[k] > b[k] ? a[k] - b[k] : b[k] - a[k]);
  return s;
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

// Copies len bytes with 16- and 8-byte moves, the last one overlapping the one before it.
inline void copy_span(const uint8_t* src, uint8_t* dst, size_t len) {
  if (len >= 16) {
    size_t j = 0;
    for (; j + 16 <= len; j += 16) store16(dst + j, load16(src + j));
    if (j < len) store16(dst + len - 16, load16(src + len - 16));
  } else if (len >= 8) {
    store8(dst, load8(src));
    store8(dst + len - 8, load8(src + len - 8));
  } else if (len >= 4) {
    uint32_t x0, x1;
    std::memcpy(&x0, src, 4);
    std::memcpy(&x1, src + len - 4, 4);
    std::memcpy(dst, &x0, 4);
    std::memcpy(dst + len - 4, &x1, 4);
  } else {
    for (size_t j = 0; j < len; ++j) dst[j] = src[j];
  }
}

}  // namespace

uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) {
  return sad_impl(a, b, n);
}

void block_sums(const uint8_t* v, size_t n, uint16_t* out) {
  block_sums_impl(v, n, out);
}

uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n) {
  return block_bound_impl(a, b, n);
}

Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound) {
  return generic::bank_winner<Ops>(query, bank, bound);
}

void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  generic::bank_sads<Ops>(query, bank, out);
}

// The accumulators live across rows: no horizontal sum per row.
uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w, int h) {
  __m128i acc0 = _mm_setzero_si128(), acc1 = _mm_setzero_si128();
  uint32_t tail = 0;
  for (int y = 0; y < h; ++y, a += a_stride, b += b_stride) {
    int x = 0;
    for (; x + 32 <= w; x += 32) {
      acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + x), load16(b + x)));
      acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(load16(a + x + 16), load16(b + x + 16)));
    }
    if (x + 16 <= w) {
      acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(load16(a + x), load16(b + x)));
      x += 16;
    }
    if (x + 8 <= w) {
      acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(load8(a + x), load8(b + x)));
      x += 8;
    }
    for (; x < w; ++x) tail += static_cast<uint32_t>(std::abs(int{a[x]} - int{b[x]}));
  }
  return static_cast<uint32_t>(hsum64(_mm_add_epi64(acc0, acc1))) + tail;
}

// Four offsets at a time: each 16-byte chunk of the reference row is loaded once and compared with the
// target at four shifts.
void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, int h,
             int n, uint32_t* out) {
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    __m128i acc0 = _mm_setzero_si128(), acc1 = _mm_setzero_si128();
    __m128i acc2 = _mm_setzero_si128(), acc3 = _mm_setzero_si128();
    uint32_t tail[4] = {0, 0, 0, 0};
    for (int y = 0; y < h; ++y) {
      const uint8_t* r = ref + y * ref_stride;
      const uint8_t* t = tgt + y * tgt_stride + k;
      int x = 0;
      for (; x + 16 <= w; x += 16) {
        const __m128i rv = load16(r + x);
        acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(rv, load16(t + x)));
        acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(rv, load16(t + x + 1)));
        acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(rv, load16(t + x + 2)));
        acc3 = _mm_add_epi64(acc3, _mm_sad_epu8(rv, load16(t + x + 3)));
      }
      if (x + 8 <= w) {
        const __m128i rv = load8(r + x);
        acc0 = _mm_add_epi64(acc0, _mm_sad_epu8(rv, load8(t + x)));
        acc1 = _mm_add_epi64(acc1, _mm_sad_epu8(rv, load8(t + x + 1)));
        acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(rv, load8(t + x + 2)));
        acc3 = _mm_add_epi64(acc3, _mm_sad_epu8(rv, load8(t + x + 3)));
        x += 8;
      }
      for (; x < w; ++x) {
        for (int j = 0; j < 4; ++j) tail[j] += static_cast<uint32_t>(std::abs(int{r[x]} - int{t[x + j]}));
      }
    }
    out[k + 0] = static_cast<uint32_t>(hsum64(acc0)) + tail[0];
    out[k + 1] = static_cast<uint32_t>(hsum64(acc1)) + tail[1];
    out[k + 2] = static_cast<uint32_t>(hsum64(acc2)) + tail[2];
    out[k + 3] = static_cast<uint32_t>(hsum64(acc3)) + tail[3];
  }
  for (; k < n; ++k) out[k] = block_sad(ref, ref_stride, tgt + k, tgt_stride, w, h);
}

void gather(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans, uint8_t* out) {
  for (size_t i = 0; i < nspans; ++i) {
    const size_t len = static_cast<size_t>(spans[i].len);
    copy_span(window + spans[i].y * stride + spans[i].x, out, len);
    out += len;
  }
}

void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i bias = _mm_set1_epi16(static_cast<short>(0xff00));
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m128i d = _mm_subs_epu8(load16(in + i), load16(black + i));
    const __m128i g0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(gain + i));
    const __m128i g1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(gain + i + 8));
    // unpack(zero, d) puts d in the high byte: d * 256.
    __m128i r0 = _mm_mulhi_epu16(_mm_unpacklo_epi8(zero, d), g0);
    __m128i r1 = _mm_mulhi_epu16(_mm_unpackhi_epi8(zero, d), g1);
    // Saturate to 255 without SSE4.1's min_epu16: (r + 0xff00, saturating) - 0xff00.
    r0 = _mm_subs_epu16(_mm_adds_epu16(r0, bias), bias);
    r1 = _mm_subs_epu16(_mm_adds_epu16(r1, bias), bias);
    store16(out + i, _mm_packus_epi16(r0, r1));
  }
  if (i < n) ref::shade_row(in + i, black + i, gain + i, out + i, n - i);
}

// As the AVX-512 variant with two lanes: each group in four quarters of two vectors. SSE2's 16-bit
// minimum is signed, which serves: the sums stay under 2^15 and the lanes' high words are zero.
void screen_row(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank, size_t groups,
                uint16_t* out) {
  if (groups == 0) {
    std::fill(out, out + n, uint16_t{UINT16_MAX});
    return;
  }
  __m128i mk[8];
  for (size_t j = 0; j < 8; ++j) mk[j] = _mm_unpacklo_epi64(load8(mask + 8 * j), load8(mask + 8 * j));
  for (size_t i = 0; i < n; ++i) {
    __m128i q[8];
    for (size_t j = 0; j < 8; ++j) {
      const __m128i v = load8(rows[j] + i);
      q[j] = _mm_and_si128(_mm_unpacklo_epi64(v, v), mk[j]);
    }
    __m128i best = _mm_set1_epi32(0x7fff);
    for (size_t g = 0; g < groups; ++g) {
      const uint8_t* grp = bank + g * kScreenGroupBytes;
      for (size_t quarter = 0; quarter < 4; ++quarter) {
        __m128i s = _mm_sad_epu8(q[0], load16(grp + 16 * quarter));
        for (size_t j = 1; j < 8; ++j)
          s = _mm_add_epi64(s, _mm_sad_epu8(q[j], load16(grp + 64 * j + 16 * quarter)));
        best = _mm_min_epi16(best, s);
      }
    }
    out[i] = static_cast<uint16_t>(std::min(_mm_extract_epi16(best, 0), _mm_extract_epi16(best, 4)));
  }
}

}  // namespace headtrack::kernels::sse2
