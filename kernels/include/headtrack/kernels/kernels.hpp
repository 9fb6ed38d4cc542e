// The kernel family the tracker spends its time in: SAD of vectors, the SOM bank winner, block SAD,
// the stereo disparity run, ellipse gathering, and shading correction. One scalar reference per kernel
// (kernels/src/ref.cpp) states the contract; SSE2, AVX2 and AVX-512BW variants must give the same
// results bit for bit. A Table holds one function pointer per kernel, chosen once for a level.
//
// Buffer contract, common to every kernel:
// - no alignment is required of any pointer; strides are in bytes and may be any value >= the width;
// - a kernel reads exactly the bytes its arguments describe and writes exactly its outputs, nothing
//   around them (tests check this with canary bytes and exact-size allocations);
// - SAD sums are uint32_t: inputs are limited to 16,843,009 byte pairs (2^32 / 255) per sum.
#pragma once

#include <cstddef>
#include <cstdint>

#include "headtrack/kernels/cpu.hpp"

namespace headtrack::kernels {

// Sum of |a[i] - b[i]| over n bytes.
using SadFn = uint32_t (*)(const uint8_t* a, const uint8_t* b, size_t n);

// Block sums: the byte sums of a vector's consecutive blocks of kSumBlock bytes, block k over bytes
// [64 k, min(64 k + 64, len)) (the last one shorter), sum_blocks(len) of them. Summed over the blocks,
// |block sum of the query - block sum of v| is a lower bound on SAD(query, v), never looser than the byte-sum
// bound; its part over the blocks not compared yet bounds what a partial SAD has still to add.
inline constexpr size_t kSumBlock = 64;
inline constexpr size_t kMaxSumBlocks = 1024;  // vectors up to 65,536 bytes; longer ones ignore block sums
inline constexpr size_t sum_blocks(size_t len) {
  return (len + kSumBlock - 1) / kSumBlock;
}

// A bank of `count` vectors of `len` bytes; vector i starts at data + i * stride (stride >= len).
// `sums`, when not null, holds each vector's byte sum: |sum(query) - sum(v)| is a lower bound on
// SAD(query, v) that lets the winner search skip vectors without reading them. `block_sums`, when not
// null (and sum_blocks(len) <= kMaxSumBlocks), holds each vector's block sums, vector i's at
// block_sums + i * sum_blocks(len): the tighter bound, used in place of `sums`, before and during the
// comparison of each vector.
struct BankView {
  const uint8_t* data = nullptr;
  size_t count = 0;
  size_t len = 0;
  size_t stride = 0;
  const uint32_t* sums = nullptr;
  const uint16_t* block_sums = nullptr;
};

struct Winner {
  uint32_t index = UINT32_MAX;  // UINT32_MAX for an empty bank
  uint32_t sad = UINT32_MAX;
  friend bool operator==(const Winner&, const Winner&) = default;
};

// The vector of the bank closest to the query by SAD, among those whose SAD is under `bound`
// (UINT32_MAX: the whole bank). Tie rule: the lowest index wins among equal SADs. Exact:
// partial-distance elimination and the sum bound only skip vectors that cannot win, and a bound
// starts the pruning at once (a caller that only needs a window better than one it has). When no
// vector is under the bound: {UINT32_MAX, bound} (an empty bank: Winner{} with UINT32_MAX).
using BankWinnerFn = Winner (*)(const uint8_t* query, const BankView& bank, uint32_t bound);

// The block sums of n bytes (see kSumBlock) into out, sum_blocks(n) of them.
using BlockSumsFn = void (*)(const uint8_t* v, size_t n, uint16_t* out);

// Every SAD of the query against the bank, no pruning: out[i] = SAD(query, vector i).
using BankSadsFn = void (*)(const uint8_t* query, const BankView& bank, uint32_t* out);

// SAD of two w x h blocks with their own strides.
using BlockSadFn = uint32_t (*)(const uint8_t* a, ptrdiff_t a_stride, const uint8_t* b, ptrdiff_t b_stride,
                                int w, int h);

// The disparity run: out[k] = block SAD of the w x h block at `ref` against the block at `tgt + k`, for
// k in [0, n). Reads tgt rows over [tgt, tgt + w + n - 1).
using SadRunFn = void (*)(const uint8_t* ref, ptrdiff_t ref_stride, const uint8_t* tgt, ptrdiff_t tgt_stride,
                          int w, int h, int n, uint32_t* out);

// A horizontal run of pixels of a window, relative to the window's top-left pixel.
struct Span {
  int32_t y = 0;
  int32_t x = 0;
  int32_t len = 0;
};

// Copies the pixels of the spans, in order, into out (which holds the sum of the span lengths).
using GatherFn = void (*)(const uint8_t* window, ptrdiff_t stride, const Span* spans, size_t nspans,
                          uint8_t* out);

// Shading correction of one row, fixed point (DESIGN.md, thesis 4.2.3):
// out[i] = min(255, (max(in[i] - black[i], 0) * 256 * gain[i]) >> 16), gain in Q8.8, that is
// gain = round(256 * constant / (white - black)) computed by the calibration.
using ShadeRowFn = void (*)(const uint8_t* in, const uint8_t* black, const uint16_t* gain, uint8_t* out,
                            size_t n);

// One step of Kohonen SOM training (thesis eq. 6.6): a weight vector moved towards a training vector,
// and its bytes for the winner search rewritten in the same pass; returns the sum of the bytes.
//   w[i] = w[i] + rate * (x[i] - w[i])   in float: a multiply, then an add, never fused
//   bytes[i] = weight_to_byte(w[i])
// Every variant gives the scalar reference's bits (the kernels are compiled without contraction of
// multiply-adds and do the same operations in the same order), so a seed trains the same map anywhere.
using SomUpdateFn = uint32_t (*)(float* w, const uint8_t* x, float rate, size_t n, uint8_t* bytes);

// The Kohonen layer's output (thesis eq. 6.1-6.2, the LAMSTAR modules of chapter 6): the dot product of
// a query with each of `count` weight vectors of `len` int16 values (vector i at bank + i * stride
// elements, stride >= len), and the largest one wins. Exact integer arithmetic: every variant gives the
// reference's winner and dot. Ties go to the lowest index; an empty bank gives DotWinner{}.
// Range: values in [-32767, 32767] (not -32768), and sum |query[j] * v[j]| below 2^31 for every vector,
// so that no order of summation overflows.
struct DotWinner {
  uint32_t index = UINT32_MAX;
  int32_t dot = INT32_MIN;
  friend bool operator==(const DotWinner&, const DotWinner&) = default;
};
using BankDotMaxFn = DotWinner (*)(const int16_t* query, const int16_t* bank, size_t count, size_t len,
                                   size_t stride);

// The recognition scan's screening pass (stages/scan/recognition_scan.hpp): a row of n windows of 8 rows
// of 8 bytes each (a face window's 8 x 8 cell means); row j of window i is the 8 bytes at rows[j] + i,
// ANDed with mask[8j .. 8j + 7] (0xFF to keep a byte, 0 to drop it). out[i] = the smallest SAD of the
// masked window against the 8 * groups vectors of `bank`, which is in the screen layout; UINT16_MAX when
// groups is 0. Reads rows[j][0 .. n + 7), the 64 mask bytes and groups * 512 bank bytes. The sums fit
// 16 bits (64 x 255 = 16,320).
// Screen layout (screen_layout()): group g is 512 bytes; its bytes 64j + 8m .. 64j + 8m + 7 are the bytes
// 8j .. 8j + 7 of vector 8g + m, so one 64-byte load holds chunk j of eight vectors.
using ScreenRowFn = void (*)(const uint8_t* const* rows, size_t n, const uint8_t* mask, const uint8_t* bank,
                             size_t groups, uint16_t* out);

inline constexpr size_t kScreenBytes = 64;        // one screening vector: 8 x 8 cells
inline constexpr size_t kScreenGroupBytes = 512;  // eight of them in the screen layout

// Writes `count` screening vectors (vector k at vectors + 64 k) in the screen layout into `out`, which
// holds screen_groups(count) * 512 bytes; the last group is filled up with copies of the last vector (a
// repeat never changes a minimum). Returns the number of groups.
inline size_t screen_groups(size_t count) {
  return (count + 7) / 8;
}
size_t screen_layout(const uint8_t* vectors, size_t count, uint8_t* out);

// A weight rounded to a byte: trunc(clamp(v + 0.5, 0, 255)).
inline uint8_t weight_to_byte(float v) {
  const float r = v + 0.5f;
  return static_cast<uint8_t>(r < 0.f ? 0.f : (r > 255.f ? 255.f : r));
}

struct Table {
  SadFn sad = nullptr;
  BankWinnerFn bank_winner = nullptr;
  BankSadsFn bank_sads = nullptr;
  BlockSadFn block_sad = nullptr;
  SadRunFn sad_run = nullptr;
  GatherFn gather = nullptr;
  ShadeRowFn shade_row = nullptr;
  SomUpdateFn som_update = nullptr;
  BankDotMaxFn bank_dot_max = nullptr;
  ScreenRowFn screen_row = nullptr;
  BlockSumsFn block_sums = nullptr;

  // The variant chosen for each kernel ("scalar", "sse2", "avx2", "avx512"): a level keeps the variant
  // of the level below for a kernel where its own does not beat it.
  struct Names {
    const char* sad = "";
    const char* bank_winner = "";
    const char* bank_sads = "";
    const char* block_sad = "";
    const char* sad_run = "";
    const char* gather = "";
    const char* shade_row = "";
    const char* som_update = "";
    const char* bank_dot_max = "";
    const char* screen_row = "";
    const char* block_sums = "";
  } names;
};

// The table for one level (clamped to what the hardware supports). Tables are built once, immutable.
const Table& table_for(CpuLevel level);

// The table of active_level(): what the program uses.
const Table& active();

// Byte sum of a vector, for BankView::sums.
uint32_t byte_sum(const uint8_t* v, size_t n);

}  // namespace headtrack::kernels
