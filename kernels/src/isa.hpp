// Per-ISA kernel entry points. Each ISA lives in its own namespace and its own file, compiled with its
// own flags only (cmake/HeadtrackBuild.cmake), so that no helper of a wider ISA leaks into a narrower one.
#pragma once

#include "headtrack/kernels/kernels.hpp"

#define HEADTRACK_DECLARE_KERNELS                                                                         \
  uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n);                                             \
  Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound);                         \
  void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out);                              \
  uint32_t block_sad(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride, int w,   \
                     int h);                                                                              \
  void sad_run(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride, int w, \
               int h, int n, uint32_t* out);                                                              \
  void gather(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans, uint8_t* out);   \
  void shade_row(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out, size_t n);  \
  uint32_t som_update(float* w, const uint8_t* x, float rate, size_t n, uint8_t* bytes);                  \
  void screen_row(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank,         \
                  size_t groups, uint16_t* out);                                                          \
  void block_sums(const uint8_t* v, size_t n, uint16_t* out);                                             \
  uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n);

namespace headtrack::kernels {
namespace ref {
HEADTRACK_DECLARE_KERNELS
}
namespace sse2 {
HEADTRACK_DECLARE_KERNELS
}
namespace avx2 {
HEADTRACK_DECLARE_KERNELS
}
namespace avx512 {
HEADTRACK_DECLARE_KERNELS
}

// Bank vectors are compared in chunks of this many bytes between checks against the best so far.
// A multiple of kSumBlock: a chunk ends at a block's end (or at the vector's).
inline constexpr size_t kPdeChunk = 512;
static_assert(kPdeChunk % kSumBlock == 0);

}  // namespace headtrack::kernels
