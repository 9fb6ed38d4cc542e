// Loops shared by the SIMD variants, parameterized by an ISA's primitive operations. Each ISA file
// instantiates them with its own Ops type (declared in its own namespace), so every instantiation is
// compiled with that file's flags only.
//
// Ops provides:
//   static uint32_t sad(const uint8_t* a, const uint8_t* b, size_t n);
//   static uint32_t sum(const uint8_t* a, size_t n);
//   static void sad4(const uint8_t* q, const uint8_t* const v[4], size_t n, uint32_t out[4]);
//     (four SADs against one query: each query load serves four vectors)
//   static void block_sums(const uint8_t* v, size_t n, uint16_t* out);
//   static uint32_t block_bound(const uint16_t* a, const uint16_t* b, size_t n);  // sum of |a[k] - b[k]|
#pragma once

#include <algorithm>

#include "isa.hpp"

namespace headtrack::kernels::generic {

// |sum(query) - sum(v)|: the byte-sum lower bound on SAD(query, v).
inline uint32_t sum_bound(uint32_t s, uint32_t qsum) {
  return s > qsum ? s - qsum : qsum - s;
}

// Candidates go in groups of four, compared chunk by chunk together (one query load serves four
// vectors). A group stops as soon as every one of its partial sums, plus its block bound on the bytes
// still to compare (with block sums), has reached the best SAD known when the group started: none of
// them can win. Otherwise the four full SADs replace the best in index order, each only when strictly
// below it. The result is the exhaustive winner with ties to the lowest index, whatever was pruned.
//
// One group of g <= 4 candidates against `best`. kBlocks: rest[j] is the block bound on candidate j's
// bytes not compared yet (qb the query's block sums, nb their count), kept up to date chunk by chunk.
template <class Ops, bool kBlocks>
inline void compare_group(const uint8_t* query, const BankView& bank, const size_t group[4], size_t g,
                          uint32_t rest[4], const uint16_t* qb, size_t nb, Winner& best) {
  const uint8_t* v[4];
  for (size_t j = 0; j < 4; ++j) v[j] = bank.data + group[j < g ? j : 0] * bank.stride;
  uint32_t sum[4] = {0, 0, 0, 0};
  for (size_t off = 0; off < bank.len;) {
    const size_t chunk = std::min(kPdeChunk, bank.len - off);
    const uint8_t* at[4] = {v[0] + off, v[1] + off, v[2] + off, v[3] + off};
    uint32_t part[4];
    Ops::sad4(query + off, at, chunk, part);
    bool any_alive = false;
    if constexpr (kBlocks) {
      const size_t b0 = off / kSumBlock, bn = sum_blocks(off + chunk) - b0;
      for (size_t j = 0; j < g; ++j) {
        sum[j] += part[j];
        rest[j] -= Ops::block_bound(qb + b0, bank.block_sums + group[j] * nb + b0, bn);
        any_alive |= sum[j] + rest[j] < best.sad;
      }
    } else {
      for (size_t j = 0; j < 4; ++j) {
        sum[j] += part[j];
        any_alive |= j < g && sum[j] < best.sad;
      }
    }
    off += chunk;
    if (!any_alive) return;  // pruned: none of them can win
  }
  for (size_t j = 0; j < g; ++j) {
    if (sum[j] < best.sad) best = {static_cast<uint32_t>(group[j]), sum[j]};
  }
}

// Without block sums (recognition's scorer: windows near the face in a bank of alike vectors, where the
// block bound costs more than it saves), the byte-sum bound vector by vector. The batched form below,
// run without block sums, made a recognition frame 4-6 % slower (bench_pipeline recognition cases).
template <class Ops>
inline Winner bank_winner_sums(const uint8_t* query, const BankView& bank, uint32_t bound) {
  Winner best{UINT32_MAX, bound};
  const uint32_t qsum = bank.sums != nullptr ? Ops::sum(query, bank.len) : 0;
  size_t group[4];
  size_t i = 0;
  while (i < bank.count) {
    // Up to four candidates that the sum bound does not rule out.
    size_t g = 0;
    for (; i < bank.count && g < 4; ++i) {
      if (bank.sums != nullptr && sum_bound(bank.sums[i], qsum) >= best.sad) continue;
      group[g++] = i;
    }
    if (g == 0) break;
    compare_group<Ops, false>(query, bank, group, g, nullptr, nullptr, 0, best);
  }
  return best;
}

template <class Ops>
inline Winner bank_winner(const uint8_t* query, const BankView& bank, uint32_t bound) {
  const size_t nb = sum_blocks(bank.len);
  const bool blocks = bank.block_sums != nullptr && nb <= kMaxSumBlocks;
  if (!blocks) return bank_winner_sums<Ops>(query, bank, bound);
  Winner best{UINT32_MAX, bound};
  uint16_t qb[kMaxSumBlocks];
  Ops::block_sums(query, bank.len, qb);
  // The byte-sum bound first where both are given: it costs a subtraction, and the block bound, never
  // looser, only has to rule out what it lets through.
  const bool sums = bank.sums != nullptr;
  uint32_t qsum = 0;
  if (sums)
    for (size_t k = 0; k < nb; ++k) qsum += qb[k];
  // The byte-sum bound of 64 vectors at once, without a branch per vector, against the best SAD at the
  // batch's start: a superset of the vectors it lets through later, each checked again when taken.
  size_t base = 0;
  uint64_t mask = 0;  // the vectors of [base, base + 64) still to take
  const auto load_batch = [&] {
    const size_t n = std::min<size_t>(64, bank.count - base);
    if (!sums) {
      mask = n == 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1;
      return;
    }
    uint64_t m = 0;
    for (size_t j = 0; j < n; ++j)
      m |= static_cast<uint64_t>(sum_bound(bank.sums[base + j], qsum) < best.sad) << j;
    mask = m;
  };
  if (bank.count > 0) load_batch();
  size_t group[4];
  uint32_t rest[4];  // the block bound on the bytes not compared yet
  while (true) {
    // Up to four candidates, in index order, that the bounds do not rule out.
    size_t g = 0;
    while (g < 4) {
      if (mask == 0) {
        if (base + 64 >= bank.count) break;
        base += 64;
        load_batch();
        continue;
      }
      const size_t i = base + static_cast<size_t>(__builtin_ctzll(mask));
      mask &= mask - 1;
      if (sums && sum_bound(bank.sums[i], qsum) >= best.sad) continue;
      const uint32_t lower = Ops::block_bound(qb, bank.block_sums + i * nb, nb);
      if (lower >= best.sad) continue;
      rest[g] = lower;
      group[g++] = i;
    }
    if (g == 0) break;
    compare_group<Ops, true>(query, bank, group, g, rest, qb, nb, best);
  }
  return best;
}

template <class Ops>
inline void bank_sads(const uint8_t* query, const BankView& bank, uint32_t* out) {
  size_t i = 0;
  for (; i + 4 <= bank.count; i += 4) {
    const uint8_t* v[4] = {bank.data + i * bank.stride, bank.data + (i + 1) * bank.stride,
                           bank.data + (i + 2) * bank.stride, bank.data + (i + 3) * bank.stride};
    Ops::sad4(query, v, bank.len, out + i);
  }
  for (; i < bank.count; ++i) out[i] = Ops::sad(query, bank.data + i * bank.stride, bank.len);
}

}  // namespace headtrack::kernels::generic
