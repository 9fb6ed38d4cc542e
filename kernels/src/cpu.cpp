#include "headtrack/kernels/cpu.hpp"

#include <cpuid.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace headtrack::kernels {
namespace {

struct Regs {
  unsigned a = 0, b = 0, c = 0, d = 0;
};

Regs cpuid(unsigned leaf, unsigned sub) {
  Regs r;
  __cpuid_count(leaf, sub, r.a, r.b, r.c, r.d);
  return r;
}

uint64_t xgetbv0() {
  uint32_t lo = 0, hi = 0;
  // xgetbv with ecx = 0 (XCR0); encoded as bytes so that no -mxsave is needed on this file.
  __asm__ volatile(".byte 0x0f, 0x01, 0xd0" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<uint64_t>(hi) << 32) | lo;
}

CpuFeatures read_features() {
  CpuFeatures f;
  const Regs r0 = cpuid(0, 0);
  char vendor[13] = {};
  std::memcpy(vendor + 0, &r0.b, 4);
  std::memcpy(vendor + 4, &r0.d, 4);
  std::memcpy(vendor + 8, &r0.c, 4);
  f.vendor = vendor;
  const unsigned max_leaf = r0.a;
  const Regs r1 = cpuid(1, 0);
  f.sse2 = (r1.d >> 26) & 1;
  f.ssse3 = (r1.c >> 9) & 1;
  f.sse41 = (r1.c >> 19) & 1;
  const bool osxsave = (r1.c >> 27) & 1;
  const bool avx = (r1.c >> 28) & 1;
  if (osxsave) {
    const uint64_t xcr0 = xgetbv0();
    f.os_ymm = (xcr0 & 0x6) == 0x6;
    f.os_zmm = f.os_ymm && (xcr0 & 0xe0) == 0xe0;
  }
  if (max_leaf >= 7) {
    const Regs r7 = cpuid(7, 0);
    f.avx2 = avx && f.os_ymm && ((r7.b >> 5) & 1);
    f.avx512f = f.os_zmm && ((r7.b >> 16) & 1);
    f.avx512bw = f.os_zmm && ((r7.b >> 30) & 1);
    f.avx512vl = f.os_zmm && ((r7.b >> 31) & 1);
  }
  const Regs rx = cpuid(0x80000000u, 0);
  if (rx.a >= 0x80000004u) {
    char brand[49] = {};
    for (unsigned i = 0; i < 3; ++i) {
      const Regs r = cpuid(0x80000002u + i, 0);
      std::memcpy(brand + 16 * i + 0, &r.a, 4);
      std::memcpy(brand + 16 * i + 4, &r.b, 4);
      std::memcpy(brand + 16 * i + 8, &r.c, 4);
      std::memcpy(brand + 16 * i + 12, &r.d, 4);
    }
    f.brand = brand;
    const auto first = f.brand.find_first_not_of(' ');
    f.brand = first == std::string::npos ? std::string() : f.brand.substr(first);
    while (!f.brand.empty() && f.brand.back() == ' ') f.brand.pop_back();
  }
  return f;
}

constexpr int kUnset = -1;
std::atomic<int> g_selected{kUnset};

}  // namespace

const CpuFeatures& detect_cpu() {
  static const CpuFeatures features = read_features();
  return features;
}

CpuLevel hardware_level() {
  const CpuFeatures& f = detect_cpu();
  if (!f.sse2) return CpuLevel::kScalar;
  if (!f.avx2) return CpuLevel::kSse2;
  if (!(f.avx512f && f.avx512bw && f.avx512vl)) return CpuLevel::kAvx2;
  return CpuLevel::kAvx512;
}

std::string_view level_name(CpuLevel level) {
  switch (level) {
    case CpuLevel::kScalar:
      return "scalar";
    case CpuLevel::kSse2:
      return "sse2";
    case CpuLevel::kAvx2:
      return "avx2";
    case CpuLevel::kAvx512:
      return "avx512";
  }
  return "?";
}

std::optional<CpuLevel> parse_level(std::string_view text) {
  if (text == "native") return hardware_level();
  for (CpuLevel level : kAllLevels) {
    if (text == level_name(level)) return level;
  }
  return std::nullopt;
}

EnvLevel level_from_environment() {
  const char* env = std::getenv("HEADTRACK_CPU");
  if (env == nullptr || *env == '\0') return {hardware_level(), {}, {}};
  const auto parsed = parse_level(env);
  if (!parsed) {
    return {hardware_level(),
            std::string("HEADTRACK_CPU='") + env + "' is not one of scalar, sse2, avx2, avx512, native",
            {}};
  }
  // Asked for more than the CPU has: the kernels run one level lower, said so (a CI that forces every
  // level must not pass a level it never ran: tests/kernels checks it under HEADTRACK_REQUIRE_DATA).
  if (*parsed > hardware_level()) {
    return {hardware_level(),
            {},
            std::string("HEADTRACK_CPU=") + env + ": this CPU has " +
                std::string(level_name(hardware_level())) + " at most; the kernels use " +
                std::string(level_name(hardware_level()))};
  }
  return {*parsed, {}, {}};
}

CpuLevel select_level(CpuLevel requested) {
  const CpuLevel level = std::min(requested, hardware_level());
  g_selected.store(static_cast<int>(level));
  return level;
}

CpuLevel active_level() {
  int v = g_selected.load();
  if (v == kUnset) {
    int expected = kUnset;
    g_selected.compare_exchange_strong(expected, static_cast<int>(level_from_environment().level));
    v = g_selected.load();
  }
  return static_cast<CpuLevel>(v);
}

}  // namespace headtrack::kernels
