// `headtrack latency-report FILE --out DIR [--warmup N|Xs]`: percentiles per stage and end to end from a
// latency log (written by --latency-log), as DIR/report.md and DIR/index.html with inline SVG plots.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "cli.hpp"
#include "profiling/latency_log.hpp"
#include "profiling/latency_report.hpp"

namespace headtrack::app {
namespace {

struct LatencyReportOptions {
  std::string log;
  std::string out;
  std::string warmup = std::to_string(profiling::kDefaultWarmupFrames);
};

void run_latency_report(const LatencyReportOptions& o) {
  profiling::Warmup warmup;
  try {
    warmup = profiling::parse_warmup(o.warmup);
  } catch (const profiling::ReportError& e) {
    throw UsageError(std::string("--warmup: ") + e.what());
  }
  try {
    const auto log = profiling::read_latency_log(o.log);
    const auto report = profiling::make_report(log, warmup);
    profiling::write_report(report, o.out);
    fmt::print("{}\n", profiling::report_markdown(report));
    fmt::print("report written to {}/report.md and {}/index.html\n", o.out, o.out);
  } catch (const profiling::LatencyLogError& e) {
    throw Error(e.what());
  } catch (const profiling::ReportError& e) {
    throw Error(e.what());
  }
}

void add_latency_report_command(CLI::App& app) {
  auto opts = std::make_shared<LatencyReportOptions>();
  auto* cmd =
      app.add_subcommand("latency-report",
                         "Percentiles of every stage's latency and the end-to-end latency of a latency log "
                         "(from --latency-log), as DIR/report.md and DIR/index.html with plots");
  cmd->add_option("FILE", opts->log, "Latency log written by --latency-log")->required();
  cmd->add_option("--out", opts->out,
                  "Folder for report.md and index.html (replaced whole if it holds a previous "
                  "report)")
      ->required();
  cmd->add_option(
      "--warmup", opts->warmup,
      "Leave out the first N frames, or the first X seconds with a trailing s (e.g. 0.5s); default " +
          std::to_string(profiling::kDefaultWarmupFrames) + " frames");
  cmd->callback([opts] { run_latency_report(*opts); });
}

const CommandRegistration kLatencyReportRegistration{90, add_latency_report_command};

}  // namespace
}  // namespace headtrack::app
