// Instruction-set levels, their detection from cpuid/XGETBV, and the mask that forces a lower one.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace headtrack::kernels {

// Ordered: each level includes the ones below it.
enum class CpuLevel : int { kScalar = 0, kSse2 = 1, kAvx2 = 2, kAvx512 = 3 };

inline constexpr CpuLevel kAllLevels[] = {CpuLevel::kScalar, CpuLevel::kSse2, CpuLevel::kAvx2,
                                          CpuLevel::kAvx512};

struct CpuFeatures {
  bool sse2 = false;
  bool ssse3 = false;
  bool sse41 = false;
  bool avx2 = false;      // CPU flag and OS-enabled YMM state
  bool avx512f = false;   // CPU flag and OS-enabled ZMM/opmask state
  bool avx512bw = false;  // CPU flag and OS-enabled ZMM/opmask state
  bool avx512vl = false;
  bool os_ymm = false;  // XGETBV: XMM and YMM state enabled
  bool os_zmm = false;  // XGETBV: opmask, ZMM_Hi256 and Hi16_ZMM state enabled
  std::string vendor;
  std::string brand;
};

// What this CPU and OS support, read once with cpuid and XGETBV.
const CpuFeatures& detect_cpu();

// The highest level the CPU and the OS support.
CpuLevel hardware_level();

// "scalar", "sse2", "avx2", "avx512".
std::string_view level_name(CpuLevel level);

// Parses "scalar|sse2|avx2|avx512|native"; "native" means hardware_level(). Empty on anything else.
std::optional<CpuLevel> parse_level(std::string_view text);

// The level in use: min(hardware, requested). The request comes from select_level() or, before any
// call to it, from the environment variable HEADTRACK_CPU (invalid values are reported by
// level_from_environment()).
CpuLevel active_level();

// Forces the active level (clamped to the hardware). Call before any kernel is used; returns the
// level now in force.
CpuLevel select_level(CpuLevel requested);

// The level requested by HEADTRACK_CPU, clamped to the hardware; an error message if it is set to
// something that is not a level, a warning if the hardware lacks it.
struct EnvLevel {
  CpuLevel level;
  std::string error;    // empty when HEADTRACK_CPU is unset or valid
  std::string warning;  // when it asks for a level above the hardware's: which level runs instead
};
EnvLevel level_from_environment();

}  // namespace headtrack::kernels
