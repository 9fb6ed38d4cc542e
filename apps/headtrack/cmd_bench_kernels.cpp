// `headtrack bench-kernels`: runs the kernel microbenchmarks once and prints the table of ratios.
#include <fmt/format.h>

#include "cli.hpp"
#include "headtrack/kernels/cpu.hpp"
#include "io/atomic_file.hpp"
#include "kernel_benchmarks.hpp"
#include "log.hpp"
#include "profiling/machine.hpp"
#include "report.hpp"
#include "results_section.hpp"

namespace headtrack::app {
namespace {

void add_bench_kernels_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("bench-kernels",
                         "Run the kernel microbenchmarks (every variant, OpenCV, the streaming ceiling) and "
                         "print the table of ratios from one run");
  auto opts = std::make_shared<bench::RunOptions>();
  auto results = std::make_shared<std::string>();
  cmd->add_option("--repetitions", opts->repetitions,
                  "Repetitions of each benchmark; the table shows medians")
      ->default_val(5)
      ->check(CLI::Range(1, 100));
  cmd->add_option("--min-time", opts->min_time_s, "Minimum seconds per repetition")
      ->default_val(0.05)
      ->check(CLI::Range(0.001, 10.0));
  cmd->add_option("--filter", opts->filter,
                  "Only benchmarks whose name matches this regex (e.g. 'bank|ceiling')");
  cmd->add_option("--results", *results,
                  "Also write the table into this Markdown file (e.g. bench/RESULTS.md), replacing its "
                  "bench-kernels section");
  cmd->callback([opts, results] {
    bench::register_kernel_benchmarks();
    const std::string machine = profiling::describe_machine();
    log::info("running kernel benchmarks ({} repetitions each) on {}", opts->repetitions, machine);
    const auto ms = bench::run_benchmarks(*opts);
    if (ms.empty()) throw Error("--filter '" + opts->filter + "' matches no benchmark");
    const std::string table = bench::ratio_table(ms);
    const std::string head = fmt::format(
        "## Kernels (`headtrack bench-kernels`)\n\nMachine: {}. Kernels at level {}. Medians of {} "
        "repetitions "
        "from one run.\n\n",
        machine, kernels::level_name(kernels::active_level()), opts->repetitions);
    fmt::print("\n{}{}", head, table);
    if (!results->empty()) {
      bench::write_results_section(*results, "bench-kernels", head + table + "\n");
      fmt::print("\nWrote the table into {}\n", *results);
    }
  });
}

const CommandRegistration kBenchKernelsRegistration{110, add_bench_kernels_command};

}  // namespace
}  // namespace headtrack::app
