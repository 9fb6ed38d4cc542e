// The latency report of one latency log: percentiles per stage and end to end after a warm-up, frames
// dropped by reason, and an HTML page with SVG plots. `headtrack latency-report` is its command line.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/latency_record.hpp"
#include "profiling/latency_log.hpp"
#include "profiling/percentiles.hpp"

namespace headtrack::profiling {

// A bad warm-up, a warm-up that leaves nothing, an output folder that cannot be written.
class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The first frames to leave out: a number of frames, or the frames that arrived within the first
// seconds of the run (by host arrival time).
struct Warmup {
  enum class Unit { frames, seconds } unit = Unit::frames;
  int64_t frames = 100;
  double seconds = 0;
};
inline constexpr int64_t kDefaultWarmupFrames = 100;
// "N" (frames) or "Xs" (seconds, X a decimal number, e.g. 0.5s). Throws ReportError quoting the text.
Warmup parse_warmup(std::string_view text);

struct LatencyRow {
  std::string name;                // a stage name, or "end to end: arrival -> output", ...
  Summary summary;                 // ns
  std::vector<int64_t> values_ns;  // in frame order, for the plots
};

struct LatencyReport {
  std::string log_name;
  std::string source;
  engine::RunMode run_mode = engine::RunMode::replay;
  bool camera_clock_is_host = false;
  uint64_t lost = 0;  // records the log writer lost

  std::size_t frames_total = 0;     // records in the log
  std::size_t frames_warmup = 0;    // left out as warm-up
  std::string warmup_text;          // what the warm-up was, in words
  std::size_t frames_measured = 0;  // after warm-up and not dropped
  int64_t first_frame_id = 0, last_frame_id = 0;

  std::vector<LatencyRow> stages;      // one per stage that any measured frame stamped, in pipeline order
                                       // (the wait for the next pair excepted: `reading`)
  std::vector<LatencyRow> end_to_end;  // arrival -> output; camera -> output when on the host clock
  std::string end_to_end_note;         // why camera -> output is missing, where it is
  // Live runs: the reading thread waiting for the next pair (stage `wait`), idle time that is not
  // latency, reported apart from the stages.
  std::vector<LatencyRow> reading;
  int log_version = engine::kLatencyLogVersion;
  std::string capture_note;  // a version 1 live log: its capture holds the wait

  std::array<std::size_t, engine::kDropReasonCount> dropped_all{};    // by reason, whole log
  std::array<std::size_t, engine::kDropReasonCount> dropped_after{};  // by reason, after warm-up
  std::array<std::size_t, engine::kModeCount> modes{};                // measured frames by mode

  // For the time plots, after warm-up, every frame in frame order (dropped ones have mode none).
  std::vector<double> time_s;  // arrival since the first measured frame (or the frame index when absent)
  std::vector<uint8_t> mode;
  std::vector<double> e2e_time_s;  // the frames that have arrival -> output
  std::vector<double> e2e_us;
  bool time_is_frame_index = false;
};

// Throws ReportError when the warm-up leaves no frames.
LatencyReport make_report(const LatencyLog& log, const Warmup& warmup);

std::string report_markdown(const LatencyReport& report);
std::string report_html(const LatencyReport& report);

// Writes DIR/report.md and DIR/index.html into a temporary folder beside DIR, then renames it into
// place. An existing DIR is replaced only if it is empty or holds a previous report (only report.md and
// index.html); otherwise ReportError, and nothing is touched.
void write_report(const LatencyReport& report, const std::filesystem::path& dir);

}  // namespace headtrack::profiling
