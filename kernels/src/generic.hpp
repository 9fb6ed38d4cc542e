// Loops shared by the SIMD variants, parameterized by an ISA's primitive operations. Each ISA file
// instantiates them with its own Ops type (declared in its own namespace), so every instantiation is
// compiled with that file's flags only.
//
// Ops provides:
//   static uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n);
//   static uint32_t sum(const uint8_t* a, size_t n);
#pragma once

#include <algorithm>

#include "isa.hpp"

namespace headtrack::kernels::generic {

template <class Ops>
inline Winner bank_winner(const uint8_t* query, const BankView& bank) {
  Winner best;
  const uint32_t qsum = bank.sums != nullptr ? Ops::sum(query, bank.len) : 0;
  for (size_t i = 0; i < bank.count; ++i) {
    if (bank.sums != nullptr) {
      const uint32_t s = bank.sums[i];
      const uint32_t bound = s > qsum ? s - qsum : qsum - s;
      if (bound >= best.sad) continue;
    }
    const uint8_t* v = bank.data + i * bank.stride;
    uint32_t partial = 0;
    size_t off = 0;
    bool pruned = false;
    while (off < bank.len) {
      const size_t chunk = std::min(kPdeChunk, bank.len - off);
      partial += Ops::sad(query + off, v + off, chunk);
      off += chunk;
      if (partial >= best.sad) {
        pruned = true;
        break;
      }
    }
    if (!pruned) best = {static_cast<uint32_t>(i), partial};
  }
  return best;
}

template <class Ops>
inline void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  for (size_t i = 0; i < bank.count; ++i) out[i] = Ops::sad(query, bank.data + i * bank.stride, bank.len);
}

template <class Ops>
inline uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w,
                          int h) {
  uint32_t sum = 0;
  for (int y = 0; y < h; ++y) sum += Ops::sad(a + y * a_stride, b + y * b_stride, static_cast<size_t>(w));
  return sum;
}

}  // namespace headtrack::kernels::generic
