// `headtrack cpu`: what the CPU and OS support, and the variant chosen for each kernel.
#include <fmt/format.h>

#include "cli.hpp"
#include "headtrack/kernels/kernels.hpp"

namespace headtrack::app {

namespace {

void add_cpu_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "cpu", "Show the detected CPU features and the kernel variant chosen for each kernel");
  cmd->callback([] {
    namespace k = headtrack::kernels;
    const auto& f = k::detect_cpu();
    auto yes = [](bool b) { return b ? "yes" : "no"; };
    fmt::print("cpu:       {} ({})\n", f.brand.empty() ? "unknown" : f.brand, f.vendor);
    fmt::print("features:  sse2 {}  ssse3 {}  sse4.1 {}  avx2 {}  avx512f {}  avx512bw {}  avx512vl {}\n",
               yes(f.sse2), yes(f.ssse3), yes(f.sse41), yes(f.avx2), yes(f.avx512f), yes(f.avx512bw),
               yes(f.avx512vl));
    fmt::print("os state:  ymm {}  zmm {} (XGETBV)\n", yes(f.os_ymm), yes(f.os_zmm));
    fmt::print("hardware:  {}\n", k::level_name(k::hardware_level()));
    fmt::print("in use:    {}\n", k::level_name(k::active_level()));
    const k::Table& t = k::active();
    fmt::print("kernels:\n");
    fmt::print(
        "  sad          {}\n  bank_winner  {}\n  bank_sads    {}\n  block_sad    {}\n  sad_run      {}\n"
        "  gather       {}\n  shade_row    {}\n  som_update   {}\n  bank_dot_max {}\n  screen_row   {}\n"
        "  block_sums   {}\n",
        t.names.sad, t.names.bank_winner, t.names.bank_sads, t.names.block_sad, t.names.sad_run,
        t.names.gather, t.names.shade_row, t.names.som_update, t.names.bank_dot_max, t.names.screen_row,
        t.names.block_sums);
  });
}

const CommandRegistration kCpuRegistration{100, add_cpu_command};

}  // namespace
}  // namespace headtrack::app
