// A latency log: parsed, and when accepted made into the report (percentiles, Markdown, the HTML page
// with its SVG plots: finding 2's endless tick loop lived there).
#include <sstream>

#include "fuzz_support.hpp"
#include "profiling/latency_log.hpp"
#include "profiling/latency_report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace headtrack;
  std::istringstream in{std::string(reinterpret_cast<const char*>(data), size)};
  try {
    const profiling::LatencyLog log = profiling::parse_latency_log(in, "latency.csv");
    profiling::Warmup w;
    w.frames = 0;
    const profiling::LatencyReport r = profiling::make_report(log, w);
    profiling::report_markdown(r);
    profiling::report_html(r);
  } catch (const profiling::LatencyLogError&) {
  } catch (const profiling::ReportError&) {
  }
  return 0;
}
