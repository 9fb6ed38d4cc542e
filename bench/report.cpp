#include "report.hpp"

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

namespace headtrack::bench {
namespace {

class Collector : public benchmark::BenchmarkReporter {
 public:
  Collector(bool progress, bool single) : progress_(progress), single_(single) {}

  bool ReportContext(const Context&) override { return true; }

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const bool wanted = single_ ? run.run_type == Run::RT_Iteration
                                  : run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (!wanted && !run.error_occurred) continue;
      Measurement m;
      const std::string name = run.run_name.function_name;
      const auto slash = name.find('/');
      m.kernel = name.substr(0, slash);
      m.variant = slash == std::string::npos ? "" : name.substr(slash + 1);
      if (run.error_occurred) {
        m.error = run.error_message;
      } else {
        // CPU time, as the bytes_per_second counter: on a shared machine it leaves out time spent preempted.
        m.ns_per_call = run.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(run.time_unit) * 1e9;
        const auto it = run.counters.find("bytes_per_second");
        if (it != run.counters.end()) m.bytes_per_second = it->second.value;
      }
      if (progress_) {
        std::fprintf(stderr, "  %-32s %s\n", name.c_str(),
                     m.error.empty() ? fmt::format("{:10.1f} ns", m.ns_per_call).c_str() : m.error.c_str());
      }
      results.push_back(std::move(m));
    }
  }

  std::vector<Measurement> results;

 private:
  bool progress_;
  bool single_;
};

}  // namespace

std::vector<Measurement> run_benchmarks(const RunOptions& options) {
  std::vector<std::string> args = {
      "headtrack", fmt::format("--benchmark_repetitions={}", std::max(1, options.repetitions)),
      fmt::format("--benchmark_min_time={}", options.min_time_s), "--benchmark_report_aggregates_only=true"};
  if (!options.filter.empty()) args.push_back("--benchmark_filter=" + options.filter);
  std::vector<char*> argv;
  argv.reserve(args.size());
  for (auto& a : args) argv.push_back(a.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  Collector collector(options.progress, options.repetitions <= 1);
  benchmark::RunSpecifiedBenchmarks(&collector);
  return std::move(collector.results);
}

std::string ratio_table(const std::vector<Measurement>& ms) {
  double ceiling = 0;
  std::string ceiling_name;
  for (const auto& m : ms) {
    if (m.kernel == "ceiling" && m.error.empty() && m.bytes_per_second > ceiling) {
      ceiling = m.bytes_per_second;
      ceiling_name = m.variant;
    }
  }
  auto find = [&](const std::string& kernel, const std::string& variant) -> const Measurement* {
    for (const auto& m : ms) {
      if (m.kernel == kernel && m.variant == variant && m.error.empty()) return &m;
    }
    return nullptr;
  };
  auto ratio = [](const Measurement* base, const Measurement& m) {
    return base == nullptr || m.ns_per_call <= 0 ? std::string("")
                                                 : fmt::format("{:.2f}x", base->ns_per_call / m.ns_per_call);
  };
  std::string out;
  out += "| kernel | variant | time per call | GB/s | vs scalar | vs opencv | of ceiling |\n";
  out += "|---|---|---:|---:|---:|---:|---:|\n";
  for (const auto& m : ms) {
    if (!m.error.empty()) {
      out += fmt::format("| {} | {} | failed: {} | | | | |\n", m.kernel, m.variant, m.error);
      continue;
    }
    const std::string time = m.ns_per_call >= 1e4 ? fmt::format("{:.1f} us", m.ns_per_call / 1e3)
                                                  : fmt::format("{:.1f} ns", m.ns_per_call);
    const std::string of_ceiling = ceiling > 0 && m.bytes_per_second > 0
                                       ? fmt::format("{:.0f}%", 100.0 * m.bytes_per_second / ceiling)
                                       : "";
    out += fmt::format("| {} | {} | {} | {:.2f} | {} | {} | {} |\n", m.kernel, m.variant, time,
                       m.bytes_per_second / 1e9,
                       m.variant == "scalar" ? "1.00x" : ratio(find(m.kernel, "scalar"), m),
                       m.variant == "opencv" ? "1.00x" : ratio(find(m.kernel, "opencv"), m), of_ceiling);
  }
  if (ceiling > 0) {
    out += fmt::format(
        "\nCeiling: ceiling/{} = {:.1f} GB/s (byte pairs per second, two L1-resident 8 KiB buffers).\n",
        ceiling_name, ceiling / 1e9);
  }
  return out;
}

}  // namespace headtrack::bench
