// Scalar references: the contract of every kernel. Never trimmed once SIMD variants exist.
#include <algorithm>
#include <cassert>
#include <cstdlib>
#include <cstring>

#include "isa.hpp"

namespace headtrack::kernels::ref {

uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n) {
  assert(n <= 16843009u);
  uint32_t sum = 0;
  for (size_t i = 0; i < n; ++i) sum += static_cast<uint32_t>(std::abs(int{a[i]} - int{b[i]}));
  return sum;
}

void block_sums(const uint8_t* v, size_t n, uint16_t* out) {
  for (size_t k = 0; k * kSumBlock < n; ++k) {
    const size_t end = std::min(n, (k + 1) * kSumBlock);
    uint32_t s = 0;
    for (size_t i = k * kSumBlock; i < end; ++i) s += v[i];
    out[k] = static_cast<uint16_t>(s);
  }
}

uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n) {
  uint32_t s = 0;
  for (size_t k = 0; k < n; ++k) s += static_cast<uint32_t>(std::abs(int{a[k]} - int{b[k]}));
  return s;
}

Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound) {
  assert(bank.stride >= bank.len || bank.count <= 1);
  Winner best{UINT32_MAX, bound};
  const size_t nb = sum_blocks(bank.len);
  const bool blocks = bank.block_sums != nullptr && nb <= kMaxSumBlocks;
  uint16_t qb[kMaxSumBlocks];
  if (blocks) block_sums(query, bank.len, qb);
  const bool sums = bank.sums != nullptr;  // first: cheaper than the block bound, never tighter
  const uint32_t qsum = sums ? byte_sum(query, bank.len) : 0;
  for (size_t i = 0; i < bank.count; ++i) {
    if (sums) {
      const uint32_t s = bank.sums[i];
      const uint32_t lower = s > qsum ? s - qsum : qsum - s;
      if (lower >= best.sad) continue;  // cannot beat (ties go to the lower index already held)
    }
    // rest: the block bound on the SAD of the bytes not compared yet.
    const uint16_t* vb = blocks ? bank.block_sums + i * nb : nullptr;
    uint32_t rest = blocks ? block_bound(qb, vb, nb) : 0;
    if (rest >= best.sad) continue;
    const uint8_t* v = bank.data + i * bank.stride;
    uint32_t partial = 0;
    size_t off = 0;
    bool pruned = false;
    while (off < bank.len) {
      const size_t chunk = std::min(kPdeChunk, bank.len - off);
      partial += sad(query + off, v + off, chunk);
      if (blocks) {
        const size_t b0 = off / kSumBlock;
        rest -= block_bound(qb + b0, vb + b0, sum_blocks(off + chunk) - b0);
      }
      off += chunk;
      if (partial + rest >= best.sad) {
        pruned = true;
        break;
      }
    }
    if (!pruned) best = {static_cast<uint32_t>(i), partial};
  }
  return best;
}

void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  for (size_t i = 0; i < bank.count; ++i) out[i] = sad(query, bank.data + i * bank.stride, bank.len);
}

uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w, int h) {
  assert(w >= 0 && h >= 0);
  assert(static_cast<uint64_t>(w) * static_cast<uint64_t>(h) <= 16843009u);
  uint32_t sum = 0;
  for (int y = 0; y < h; ++y) sum += sad(a + y * a_stride, b + y * b_stride, static_cast<size_t>(w));
  return sum;
}

void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, int h,
             int n, uint32_t* out) {
  assert(n >= 0);
  for (int k = 0; k < n; ++k) out[k] = block_sad(ref, ref_stride, tgt + k, tgt_stride, w, h);
}

void gather(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans, uint8_t* out) {
  for (size_t i = 0; i < nspans; ++i) {
    assert(spans[i].len >= 0);
    const uint8_t* src = window + spans[i].y * stride + spans[i].x;
    for (int32_t j = 0; j < spans[i].len; ++j) *out++ = src[j];
  }
}

void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    const uint32_t d = in[i] > black[i] ? static_cast<uint32_t>(in[i] - black[i]) : 0u;
    const uint32_t v = ((d << 8) * gain[i]) >> 16;
    out[i] = static_cast<uint8_t>(v > 255 ? 255 : v);
  }
}

uint32_t som_update(float* w, const uint8_t* x, float rate, size_t n, uint8_t* bytes) {
  uint32_t sum = 0;
  for (size_t i = 0; i < n; ++i) {
    w[i] += rate * (static_cast<float>(x[i]) - w[i]);
    bytes[i] = weight_to_byte(w[i]);
    sum += bytes[i];
  }
  return sum;
}

void screen_row(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank, size_t groups,
                uint16_t* out) {
  for (size_t i = 0; i < n; ++i) {
    uint32_t best = UINT16_MAX;
    for (size_t g = 0; g < groups; ++g) {
      const uint8_t* grp = bank + g * kScreenGroupBytes;
      for (size_t m = 0; m < 8; ++m) {
        uint32_t s = 0;
        for (size_t j = 0; j < 8; ++j) {
          for (size_t b = 0; b < 8; ++b) {
            const int q = rows[j][i + b] & mask[8 * j + b];
            s += static_cast<uint32_t>(std::abs(q - int{grp[64 * j + 8 * m + b]}));
          }
        }
        best = std::min(best, s);
      }
    }
    out[i] = static_cast<uint16_t>(best);
  }
}

}  // namespace headtrack::kernels::ref
