// Scalar reference of the Kohonen dot-product kernel (kernels.hpp, BankDotMaxFn): the contract.
#include "dot.hpp"

namespace headtrack::kernels::ref {

DotWinner bank_dot_max(const int16_t* query, const int16_t* bank, size_t count, size_t len, size_t stride) {
  DotWinner best;
  for (size_t i = 0; i < count; ++i) {
    const int16_t* v = bank + i * stride;
    int32_t d = 0;
    for (size_t j = 0; j < len; ++j) d += int32_t{query[j]} * int32_t{v[j]};
    if (best.index == UINT32_MAX || d > best.dot) best = {static_cast<uint32_t>(i), d};
  }
  return best;
}

}  // namespace headtrack::kernels::ref
