// AVX2 variants. Compiled with -mavx2 (this file only); used only when cpuid and XGETBV allow.
#include <immintrin.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "generic.hpp"

namespace headtrack::kernels::avx2 {
namespace {

inline __m256i load32(const uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}
inline __m128i load16(const uint8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}
inline __m128i load8(const uint8_t* p) {
  return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
}
inline void store32(uint8_t* p, __m256i v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v);
}
inline void store16(uint8_t* p, __m128i v) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), v);
}
inline void store8(uint8_t* p, __m128i v) {
  _mm_storel_epi64(reinterpret_cast<__m128i*>(p), v);
}

inline uint64_t hsum64(__m256i v) {
  const __m128i s = _mm_add_epi64(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<uint64_t>(_mm_cvtsi128_si64(s)) + static_cast<uint64_t>(_mm_extract_epi64(s, 1));
}

inline uint32_t sad_impl(const uint8_t* a, const uint8_t* b, size_t n) {
  __m256i acc0 = _mm256_setzero_si256(), acc1 = _mm256_setzero_si256();
  __m256i acc2 = _mm256_setzero_si256(), acc3 = _mm256_setzero_si256();
  size_t i = 0;
  for (; i + 128 <= n; i += 128) {
    acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + i), load32(b + i)));
    acc1 = _mm256_add_epi64(acc1, _mm256_sad_epu8(load32(a + i + 32), load32(b + i + 32)));
    acc2 = _mm256_add_epi64(acc2, _mm256_sad_epu8(load32(a + i + 64), load32(b + i + 64)));
    acc3 = _mm256_add_epi64(acc3, _mm256_sad_epu8(load32(a + i + 96), load32(b + i + 96)));
  }
  for (; i + 32 <= n; i += 32) acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + i), load32(b + i)));
  __m128i t = _mm_setzero_si128();
  if (i + 16 <= n) {
    t = _mm_sad_epu8(load16(a + i), load16(b + i));
    i += 16;
  }
  if (i + 8 <= n) {
    t = _mm_add_epi64(t, _mm_sad_epu8(load8(a + i), load8(b + i)));
    i += 8;
  }
  acc0 = _mm256_add_epi64(acc0, _mm256_zextsi128_si256(t));
  uint64_t sum = hsum64(_mm256_add_epi64(_mm256_add_epi64(acc0, acc1), _mm256_add_epi64(acc2, acc3)));
  for (; i < n; ++i) sum += static_cast<uint64_t>(std::abs(int{a[i]} - int{b[i]}));
  return static_cast<uint32_t>(sum);
}

inline uint32_t sum_impl(const uint8_t* a, size_t n) {
  const __m256i zero = _mm256_setzero_si256();
  __m256i acc0 = zero, acc1 = zero;
  size_t i = 0;
  for (; i + 64 <= n; i += 64) {
    acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + i), zero));
    acc1 = _mm256_add_epi64(acc1, _mm256_sad_epu8(load32(a + i + 32), zero));
  }
  for (; i + 32 <= n; i += 32) acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + i), zero));
  uint64_t sum = hsum64(_mm256_add_epi64(acc0, acc1));
  for (; i < n; ++i) sum += a[i];
  return static_cast<uint32_t>(sum);
}

void sad4_impl(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]) {
  __m256i acc0 = _mm256_setzero_si256(), acc1 = _mm256_setzero_si256();
  __m256i acc2 = _mm256_setzero_si256(), acc3 = _mm256_setzero_si256();
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i x = load32(q + i);
    acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(x, load32(v[0] + i)));
    acc1 = _mm256_add_epi64(acc1, _mm256_sad_epu8(x, load32(v[1] + i)));
    acc2 = _mm256_add_epi64(acc2, _mm256_sad_epu8(x, load32(v[2] + i)));
    acc3 = _mm256_add_epi64(acc3, _mm256_sad_epu8(x, load32(v[3] + i)));
  }
  out[0] = static_cast<uint32_t>(hsum64(acc0)) + sad_impl(q + i, v[0] + i, n - i);
  out[1] = static_cast<uint32_t>(hsum64(acc1)) + sad_impl(q + i, v[1] + i, n - i);
  out[2] = static_cast<uint32_t>(hsum64(acc2)) + sad_impl(q + i, v[2] + i, n - i);
  out[3] = static_cast<uint32_t>(hsum64(acc3)) + sad_impl(q + i, v[3] + i, n - i);
}

// |a - b| of block sums (at most 16,320: signed 16-bit) summed in 32-bit lanes, 16 at a time.
inline uint32_t block_bound_impl(const uint16_t* a, const uint16_t* b, size_t n) {
  const __m256i ones = _mm256_set1_epi16(1);
  __m256i acc = _mm256_setzero_si256();
  size_t k = 0;
  for (; k + 16 <= n; k += 16) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + k));
    const __m256i y = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + k));
    acc = _mm256_add_epi32(
        acc, _mm256_madd_epi16(_mm256_sub_epi16(_mm256_max_epu16(x, y), _mm256_min_epu16(x, y)), ones));
  }
  __m128i s4 = _mm_add_epi32(_mm256_castsi256_si128(acc), _mm256_extracti128_si256(acc, 1));
  s4 = _mm_add_epi32(s4, _mm_shuffle_epi32(s4, 0x4e));
  s4 = _mm_add_epi32(s4, _mm_shuffle_epi32(s4, 0xb1));
  auto s = static_cast<uint32_t>(_mm_cvtsi128_si32(s4));
  return k < n ? s + sse2::block_bound(a + k, b + k, n - k) : s;
}

struct Ops {
  static uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) { return sad_impl(a, b, n); }
  static uint32_t sum(const uint8_t* a, size_t n) { return sum_impl(a, n); }
  static void sad4(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]) {
    sad4_impl(q, v, n, out);
  }
  static void block_sums(const uint8_t* v, size_t n, uint16_t* out) { sse2::block_sums(v, n, out); }
  static uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n) {
    return block_bound_impl(a, b, n);
  }
};

inline void copy_span(const uint8_t* src, uint8_t* dst, size_t len) {
  if (len >= 32) {
    size_t j = 0;
    for (; j + 32 <= len; j += 32) store32(dst + j, load32(src + j));
    if (j < len) store32(dst + len - 32, load32(src + len - 32));
  } else if (len >= 16) {
    store16(dst, load16(src));
    store16(dst + len - 16, load16(src + len - 16));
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

// Loads 16 bytes at p, of which only the first `valid` (< 16) may be read; the rest are zero.
inline __m128i load16_partial(const uint8_t* p, size_t valid) {
  alignas(16) uint8_t buf[16] = {};
  std::memcpy(buf, p, valid);
  return _mm_load_si128(reinterpret_cast<const __m128i*>(buf));
}

// 16 disparity offsets at once with vmpsadbw: lane 0 covers offsets k..k+7, lane 1 offsets k+8..k+15,
// each instruction compares one 4-byte quad of the reference row with 8 shifts of the target.
// Per row the 16-bit sums stay below 65536 for widths up to 256 (64 quads of at most 1020 each);
// they are widened to 32 bits after every row.
void sad_run16(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w,
               int h, int k, int n, uint32_t* out) {
  const int quads = w / 4;
  // Bytes of each target row that may be read, counted from tgt + k.
  const ptrdiff_t valid = static_cast<ptrdiff_t>(w) + n - 1 - k;
  __m256i lo32 = _mm256_setzero_si256();  // offsets k..k+7 (32-bit)
  __m256i hi32 = _mm256_setzero_si256();  // offsets k+8..k+15
  for (int y = 0; y < h; ++y) {
    const uint8_t* r = ref + y * ref_stride;
    const uint8_t* t = tgt + y * tgt_stride + k;
    __m256i acc = _mm256_setzero_si256();
    int q = 0;
    int since_widen = 0;
    auto widen = [&] {
      lo32 = _mm256_add_epi32(lo32, _mm256_cvtepu16_epi32(_mm256_castsi256_si128(acc)));
      hi32 = _mm256_add_epi32(hi32, _mm256_cvtepu16_epi32(_mm256_extracti128_si256(acc, 1)));
      acc = _mm256_setzero_si256();
      since_widen = 0;
    };
    for (; q + 2 <= quads; q += 2) {
      const int x = 4 * q;
      // lane 0: target bytes x..x+15, lane 1: x+8..x+23.
      const __m128i a0 =
          x + 16 <= valid ? load16(t + x) : load16_partial(t + x, static_cast<size_t>(valid - x));
      const __m128i a1 =
          x + 24 <= valid ? load16(t + x + 8) : load16_partial(t + x + 8, static_cast<size_t>(valid - x - 8));
      const __m256i a = _mm256_inserti128_si256(_mm256_castsi128_si256(a0), a1, 1);
      const __m256i b = _mm256_broadcastsi128_si256(load8(r + x));
      acc = _mm256_add_epi16(acc, _mm256_mpsadbw_epu8(a, b, 0));
      acc = _mm256_add_epi16(acc, _mm256_mpsadbw_epu8(a, b, 5 | (5 << 3)));
      if (++since_widen == 32) widen();
    }
    if (q < quads) {
      const int x = 4 * q;
      const __m128i a0 =
          x + 16 <= valid ? load16(t + x) : load16_partial(t + x, static_cast<size_t>(valid - x));
      const __m128i a1 =
          x + 24 <= valid ? load16(t + x + 8) : load16_partial(t + x + 8, static_cast<size_t>(valid - x - 8));
      const __m256i a = _mm256_inserti128_si256(_mm256_castsi128_si256(a0), a1, 1);
      uint32_t quad;
      std::memcpy(&quad, r + x, 4);
      const __m256i b = _mm256_set1_epi32(static_cast<int>(quad));
      acc = _mm256_add_epi16(acc, _mm256_mpsadbw_epu8(a, b, 0));
    }
    // Columns after the last whole quad: |ref[x] - tgt[x + j]| for the 16 offsets j at once.
    for (int x = 4 * quads; x < w; ++x) {
      const __m128i rv = _mm_set1_epi8(static_cast<char>(r[x]));
      const __m128i tv = load16(t + x);  // x + 15 < valid: within the run
      const __m128i d = _mm_or_si128(_mm_subs_epu8(rv, tv), _mm_subs_epu8(tv, rv));
      acc = _mm256_add_epi16(acc, _mm256_cvtepu8_epi16(d));
    }
    widen();
  }
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k), lo32);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k + 8), hi32);
}

}  // namespace

uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) {
  return sad_impl(a, b, n);
}

Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound) {
  return generic::bank_winner<Ops>(query, bank, bound);
}

void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  generic::bank_sads<Ops>(query, bank, out);
}

// The accumulators live across rows: no horizontal sum per row.
uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w, int h) {
  __m256i acc0 = _mm256_setzero_si256(), acc1 = _mm256_setzero_si256();
  __m128i acc2 = _mm_setzero_si128();
  uint32_t tail = 0;
  for (int y = 0; y < h; ++y, a += a_stride, b += b_stride) {
    int x = 0;
    for (; x + 64 <= w; x += 64) {
      acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + x), load32(b + x)));
      acc1 = _mm256_add_epi64(acc1, _mm256_sad_epu8(load32(a + x + 32), load32(b + x + 32)));
    }
    if (x + 32 <= w) {
      acc0 = _mm256_add_epi64(acc0, _mm256_sad_epu8(load32(a + x), load32(b + x)));
      x += 32;
    }
    if (x + 16 <= w) {
      acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(load16(a + x), load16(b + x)));
      x += 16;
    }
    if (x + 8 <= w) {
      acc2 = _mm_add_epi64(acc2, _mm_sad_epu8(load8(a + x), load8(b + x)));
      x += 8;
    }
    for (; x < w; ++x) tail += static_cast<uint32_t>(std::abs(int{a[x]} - int{b[x]}));
  }
  acc0 = _mm256_add_epi64(_mm256_add_epi64(acc0, acc1), _mm256_zextsi128_si256(acc2));
  return static_cast<uint32_t>(hsum64(acc0)) + tail;
}

void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, int h,
             int n, uint32_t* out) {
  int k = 0;
  if (w <= 256) {
    for (; k + 16 <= n; k += 16) sad_run16(ref, ref_stride, tgt, tgt_stride, w, h, k, n, out);
  }
  if (k < n) sse2::sad_run(ref, ref_stride, tgt + k, tgt_stride, w, h, n - k, out + k);
}

void gather(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans, uint8_t* out) {
  for (size_t i = 0; i < nspans; ++i) {
    const size_t len = static_cast<size_t>(spans[i].len);
    copy_span(window + spans[i].y * stride + spans[i].x, out, len);
    out += len;
  }
}

void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n) {
  const __m256i max255 = _mm256_set1_epi16(255);
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i d = _mm256_subs_epu8(load32(in + i), load32(black + i));
    const __m256i d0 = _mm256_slli_epi16(_mm256_cvtepu8_epi16(_mm256_castsi256_si128(d)), 8);
    const __m256i d1 = _mm256_slli_epi16(_mm256_cvtepu8_epi16(_mm256_extracti128_si256(d, 1)), 8);
    const __m256i g0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(gain + i));
    const __m256i g1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(gain + i + 16));
    const __m256i r0 = _mm256_min_epu16(_mm256_mulhi_epu16(d0, g0), max255);
    const __m256i r1 = _mm256_min_epu16(_mm256_mulhi_epu16(d1, g1), max255);
    // packus works per 128-bit lane: restore the order with a 64-bit permute.
    store32(out + i, _mm256_permute4x64_epi64(_mm256_packus_epi16(r0, r1), 0xd8));
  }
  if (i < n) sse2::shade_row(in + i, black + i, gain + i, out + i, n - i);
}

uint32_t som_update(float* w, const uint8_t* x, float rate, size_t n, uint8_t* bytes) {
  // Same operations in the same order as the reference (no FMA: the kernels build with
  // -ffp-contract=off), eight weights at a time.
  const __m256 vr = _mm256_set1_ps(rate), half = _mm256_set1_ps(0.5f);
  const __m256 lo = _mm256_setzero_ps(), hi = _mm256_set1_ps(255.f);
  __m256i acc = _mm256_setzero_si256();
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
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
  const uint32_t head = static_cast<uint32_t>(_mm_cvtsi128_si32(s));
  return head + (i < n ? ref::som_update(w + i, x + i, rate, n - i, bytes + i) : 0u);
}

// As the AVX-512 variant with four lanes: each group in two halves of four vectors. AVX2 has no 64-bit
// unsigned minimum; the 16-bit one keeps the lanes' low words (their high words are zero).
void screen_row(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank, size_t groups,
                uint16_t* out) {
  __m256i mk[8];
  for (size_t j = 0; j < 8; ++j) {
    uint64_t m;
    std::memcpy(&m, mask + 8 * j, 8);
    mk[j] = _mm256_set1_epi64x(static_cast<long long>(m));
  }
  for (size_t i = 0; i < n; ++i) {
    __m256i q[8];
    for (size_t j = 0; j < 8; ++j) {
      uint64_t v;
      std::memcpy(&v, rows[j] + i, 8);
      q[j] = _mm256_and_si256(_mm256_set1_epi64x(static_cast<long long>(v)), mk[j]);
    }
    __m256i best = _mm256_set1_epi64x(0xffff);
    for (size_t g = 0; g < groups; ++g) {
      const uint8_t* grp = bank + g * kScreenGroupBytes;
      __m256i lo = _mm256_sad_epu8(q[0], load32(grp)), hi = _mm256_sad_epu8(q[0], load32(grp + 32));
      for (size_t j = 1; j < 8; ++j) {
        lo = _mm256_add_epi64(lo, _mm256_sad_epu8(q[j], load32(grp + 64 * j)));
        hi = _mm256_add_epi64(hi, _mm256_sad_epu8(q[j], load32(grp + 64 * j + 32)));
      }
      best = _mm256_min_epu16(best, _mm256_min_epu16(lo, hi));
    }
    const __m128i b = _mm_min_epu16(_mm256_castsi256_si128(best), _mm256_extracti128_si256(best, 1));
    out[i] = static_cast<uint16_t>(std::min(_mm_extract_epi16(b, 0), _mm_extract_epi16(b, 4)));
  }
}

}  // namespace headtrack::kernels::avx2
