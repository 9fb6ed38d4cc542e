// Per-ISA entry points of the Kohonen dot-product kernel (kernels.hpp, BankDotMaxFn), in files of their
// own (dot_*.cpp) so that each is compiled with its level's flags only.
#pragma once

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::kernels {
namespace ref {
DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride);
}
namespace sse2 {
DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride);
}
namespace avx2 {
DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride);
}
namespace avx512 {
DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride);
}

// Folds four dot products of bank vectors first..first+3 into the winner so far, in index order.
// Internal linkage: each ISA file gets its own copy, compiled with its own flags (a shared inline
// function could be taken by the linker from an AVX file into the baseline).
namespace {
inline void take_best4(DotWinner& best, size_t first, const int32_t d[4]) {
  for (size_t k = 0; k < 4; ++k) {
    if (best.index == UINT32_MAX || d[k] > best.dot) best = {static_cast<uint32_t>(first + k), d[k]};
  }
}

// The loop of the SSE2 and AVX2 variants, four bank vectors per query load. Ops provides:
//   using Vec; static constexpr size_t kWidth (int16 values per Vec);
//   static Vec zero(); static Vec madd(Vec acc, const int16_t* q, const int16_t* v)  (acc + pmaddwd);
//   static int32_t sum(Vec); static int32_t rest(const int16_t* q, const int16_t* v, size_t from, size_t len)
//   (the dot product of the values from `from` on).
template <class Ops>
DotWinner bank_dot_max_by4(const int16_t* query, const int16_t* bank, size_t count, size_t len,
                           size_t stride) {
  DotWinner best;
  size_t i = 0;
  const size_t body = len - len % Ops::kWidth;
  for (; i + 4 <= count; i += 4) {
    const int16_t* v[4] = {bank + i * stride, bank + (i + 1) * stride, bank + (i + 2) * stride,
                           bank + (i + 3) * stride};
    typename Ops::Vec a0 = Ops::zero(), a1 = Ops::zero(), a2 = Ops::zero(), a3 = Ops::zero();
    for (size_t j = 0; j < body; j += Ops::kWidth) {
      a0 = Ops::madd(a0, query + j, v[0] + j);
      a1 = Ops::madd(a1, query + j, v[1] + j);
      a2 = Ops::madd(a2, query + j, v[2] + j);
      a3 = Ops::madd(a3, query + j, v[3] + j);
    }
    const int32_t d[4] = {
        Ops::sum(a0) + Ops::rest(query, v[0], body, len), Ops::sum(a1) + Ops::rest(query, v[1], body, len),
        Ops::sum(a2) + Ops::rest(query, v[2], body, len), Ops::sum(a3) + Ops::rest(query, v[3], body, len)};
    take_best4(best, i, d);
  }
  for (; i < count; ++i) {
    const int16_t* v = bank + i * stride;
    typename Ops::Vec a = Ops::zero();
    for (size_t j = 0; j < body; j += Ops::kWidth) a = Ops::madd(a, query + j, v + j);
    const int32_t d = Ops::sum(a) + Ops::rest(query, v, body, len);
    if (best.index == UINT32_MAX || d > best.dot) best = {static_cast<uint32_t>(i), d};
  }
  return best;
}

}  // namespace

}  // namespace headtrack::kernels
