#include "profiling/machine.hpp"

#include <sys/utsname.h>

#include <fmt/format.h>

#include <opencv2/core/version.hpp>
#include <thread>

#include "headtrack/kernels/cpu.hpp"

namespace headtrack::profiling {

std::string describe_machine() {
  namespace k = headtrack::kernels;
  const auto& cpu = k::detect_cpu();
  utsname u{};
  std::string os = "unknown OS";
  if (uname(&u) == 0) os = fmt::format("{} {}", u.sysname, u.release);
#if defined(__clang__)
  const std::string compiler =
      fmt::format("clang {}.{}.{}", __clang_major__, __clang_minor__, __clang_patchlevel__);
#elif defined(__GNUC__)
  const std::string compiler = fmt::format("GCC {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__);
#else
  const std::string compiler = "unknown compiler";
#endif
  return fmt::format("{} ({} logical cores, up to {}), {}, {}, OpenCV {}",
                     cpu.brand.empty() ? cpu.vendor : cpu.brand, std::thread::hardware_concurrency(),
                     k::level_name(k::hardware_level()), os, compiler, CV_VERSION);
}

}  // namespace headtrack::profiling
