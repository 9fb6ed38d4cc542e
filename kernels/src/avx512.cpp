// AVX-512BW variants. Compiled with -mavx512f -mavx512bw -mavx512vl (this file only). Tails use masked
// loads and stores, which never touch the bytes their mask excludes.
#include <immintrin.h>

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

struct Ops {
  static uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) { return sad_impl(a, b, n); }
  static uint32_t sum(const uint8_t* a, size_t n) { return sum_impl(a, n); }
};

}  // namespace

uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) {
  return sad_impl(a, b, n);
}

Winner bank_winner(const uint8_t* query, const BankView& bank) {
  return generic::bank_winner<Ops>(query, bank);
}

void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  generic::bank_sads<Ops>(query, bank, out);
}

uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w, int h) {
  return generic::block_sad<Ops>(a, a_stride, b, b_stride, w, h);
}

// Not an AVX-512 kernel of its own: AVX-512BW has no wider mpsadbw, and the AVX2 run is used.
void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, int h,
             int n, uint32_t* out) {
  avx2::sad_run(ref, ref_stride, tgt, tgt_stride, w, h, n, out);
}

void gather(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans, uint8_t* out) {
  for (size_t i = 0; i < nspans; ++i) {
    const size_t len = static_cast<size_t>(spans[i].len);
    const uint8_t* src = window + spans[i].y * stride + spans[i].x;
    size_t j = 0;
    for (; j + 64 <= len; j += 64) _mm512_storeu_si512(out + j, load64(src + j));
    if (j < len) {
      const __mmask64 m = first_bytes(len - j);
      _mm512_mask_storeu_epi8(out + j, m, _mm512_maskz_loadu_epi8(m, src + j));
    }
    out += len;
  }
}

void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n) {
  const __m512i max255 = _mm512_set1_epi16(255);
  for (size_t i = 0; i < n; i += 32) {
    const size_t m = n - i < 32 ? n - i : 32;
    const __mmask32 mask = m >= 32 ? ~__mmask32{0} : (__mmask32{1} << m) - 1;
    const __m256i x = _mm256_maskz_loadu_epi8(mask, in + i);
    const __m256i bl = _mm256_maskz_loadu_epi8(mask, black + i);
    const __m512i d = _mm512_slli_epi16(_mm512_cvtepu8_epi16(_mm256_subs_epu8(x, bl)), 8);
    const __m512i g = _mm512_maskz_loadu_epi16(mask, gain + i);
    const __m512i r = _mm512_min_epu16(_mm512_mulhi_epu16(d, g), max255);
    _mm256_mask_storeu_epi8(out + i, mask, _mm512_cvtepi16_epi8(r));
  }
}

}  // namespace headtrack::kernels::avx512
