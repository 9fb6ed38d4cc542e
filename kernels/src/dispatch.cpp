#include <algorithm>
#include <array>

#include "dot.hpp"
#include "headtrack/kernels/variants.hpp"
#include "isa.hpp"

namespace headtrack::kernels {
namespace {

#define HEADTRACK_TABLE_NO_GATHER(ns, name)                                                               \
  Table {                                                                                                 \
    ns::sad, ns::bank_winner, ns::bank_sads, ns::block_sad, ns::sad_run, nullptr, ns::shade_row, nullptr, \
        nullptr, ns::screen_row, nullptr, {                                                               \
      name, name, name, name, name, "", name, "", "", name, ""                                            \
    }                                                                                                     \
  }

#define HEADTRACK_TABLE(ns, name)                                                                            \
  Table {                                                                                                    \
    ns::sad, ns::bank_winner, ns::bank_sads, ns::block_sad, ns::sad_run, ns::gather, ns::shade_row, nullptr, \
        nullptr, ns::screen_row, nullptr, {                                                                  \
      name, name, name, name, name, name, name, "", "", name, ""                                             \
    }                                                                                                        \
  }

Table with_som_update(Table t, SomUpdateFn fn, const char* name) {
  t.som_update = fn;
  t.names.som_update = name;
  return t;
}

Table with_bank_dot_max(Table t, BankDotMaxFn fn, const char* name) {
  t.bank_dot_max = fn;
  t.names.bank_dot_max = name;
  return t;
}

Table make_variants_without_dot(CpuLevel level) {
  switch (level) {
    case CpuLevel::kScalar:
      return with_som_update(HEADTRACK_TABLE(ref, "scalar"), ref::som_update, "scalar");
    case CpuLevel::kSse2:
      return HEADTRACK_TABLE(sse2, "sse2");  // no SOM update of its own: the scalar loop serves
    case CpuLevel::kAvx2:
      return with_som_update(HEADTRACK_TABLE(avx2, "avx2"), avx2::som_update, "avx2");
    case CpuLevel::kAvx512: {
      // No gather of its own: masked stores of short spans lost to AVX2's overlapping moves.
      Table t = with_som_update(HEADTRACK_TABLE_NO_GATHER(avx512, "avx512"), avx512::som_update, "avx512");
      t.sad_run = nullptr;  // avx512::sad_run forwards to the AVX2 run
      t.names.sad_run = "";
      return t;
    }
  }
  return {};
}

Table make_variants(CpuLevel level) {
  Table t = make_variants_without_dot(level);
  if (level == CpuLevel::kScalar) {
    t.block_sums = ref::block_sums;
    t.names.block_sums = "scalar";
  } else if (level == CpuLevel::kSse2) {
    t.block_sums = sse2::block_sums;  // AVX2 keeps it: four 16-byte sums per block, as many as two of 32
    t.names.block_sums = "sse2";
  } else if (level == CpuLevel::kAvx512) {
    t.block_sums = avx512::block_sums;
    t.names.block_sums = "avx512";
  }
  switch (level) {
    case CpuLevel::kScalar:
      return with_bank_dot_max(t, ref::bank_dot_max, "scalar");
    case CpuLevel::kSse2:
      return with_bank_dot_max(t, sse2::bank_dot_max, "sse2");
    case CpuLevel::kAvx2:
      return with_bank_dot_max(t, avx2::bank_dot_max, "avx2");
    case CpuLevel::kAvx512:
      return with_bank_dot_max(t, avx512::bank_dot_max, "avx512");
  }
  return t;
}

// Upgrades level by level, as dav1d does: each level starts from the one below and replaces the kernels
// it has a faster variant of (bench/RESULTS.md has the measurements behind each choice).
Table make_table(CpuLevel level) {
  Table t = make_variants(CpuLevel::kScalar);
  for (CpuLevel l : kAllLevels) {
    if (l > level) break;
    const Table v = make_variants(l);
    auto take = [](auto& dst, const char*& dst_name, auto src, const char* src_name) {
      if (src != nullptr) {
        dst = src;
        dst_name = src_name;
      }
    };
    take(t.sad, t.names.sad, v.sad, v.names.sad);
    take(t.bank_winner, t.names.bank_winner, v.bank_winner, v.names.bank_winner);
    take(t.bank_sads, t.names.bank_sads, v.bank_sads, v.names.bank_sads);
    take(t.block_sad, t.names.block_sad, v.block_sad, v.names.block_sad);
    take(t.sad_run, t.names.sad_run, v.sad_run, v.names.sad_run);
    take(t.gather, t.names.gather, v.gather, v.names.gather);
    take(t.shade_row, t.names.shade_row, v.shade_row, v.names.shade_row);
    take(t.som_update, t.names.som_update, v.som_update, v.names.som_update);
    take(t.bank_dot_max, t.names.bank_dot_max, v.bank_dot_max, v.names.bank_dot_max);
    take(t.screen_row, t.names.screen_row, v.screen_row, v.names.screen_row);
    take(t.block_sums, t.names.block_sums, v.block_sums, v.names.block_sums);
  }
  return t;
}

}  // namespace

const Table& variants_of(CpuLevel level) {
  static const std::array<Table, 4> variants = {
      make_variants(CpuLevel::kScalar), make_variants(CpuLevel::kSse2), make_variants(CpuLevel::kAvx2),
      make_variants(CpuLevel::kAvx512)};
  return variants[static_cast<size_t>(level)];
}

const Table& table_for(CpuLevel level) {
  static const std::array<Table, 4> tables = {make_table(CpuLevel::kScalar), make_table(CpuLevel::kSse2),
                                              make_table(CpuLevel::kAvx2), make_table(CpuLevel::kAvx512)};
  return tables[static_cast<size_t>(std::min(level, hardware_level()))];
}

const Table& active() {
  return table_for(active_level());
}

size_t screen_layout(const uint8_t* vectors, size_t count, uint8_t* out) {
  const size_t groups = screen_groups(count);
  for (size_t g = 0; g < groups; ++g) {
    for (size_t m = 0; m < 8; ++m) {
      const size_t k = std::min(8 * g + m, count - 1);
      for (size_t j = 0; j < 8; ++j) {
        for (size_t b = 0; b < 8; ++b)
          out[g * kScreenGroupBytes + 64 * j + 8 * m + b] = vectors[k * kScreenBytes + 8 * j + b];
      }
    }
  }
  return groups;
}

uint32_t byte_sum(const uint8_t* v, size_t n) {
  uint32_t s = 0;
  for (size_t i = 0; i < n; ++i) s += v[i];
  return s;
}

}  // namespace headtrack::kernels
