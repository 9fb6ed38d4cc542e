#include "profiling/latency_report.hpp"

#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>

#include "profiling/svg_plot.hpp"

namespace headtrack::profiling {
namespace {

namespace e = headtrack::engine;
namespace fs = std::filesystem;

constexpr std::string_view kArrivalToOutput = "end to end: arrival -> output";
constexpr std::string_view kCameraToOutput = "end to end: camera -> output";

std::string us(int64_t ns) {
  return fmt::format("{:.1f}", static_cast<double>(ns) / 1000.0);
}

std::string ids(const std::vector<e::LatencyRecord>& r, std::size_t begin, std::size_t end) {
  if (begin >= end) {
    return "none";
  }
  return fmt::format("ids {}..{}", r[begin].frame_id, r[end - 1].frame_id);
}

LatencyRow make_row(std::string name, std::vector<int64_t> values) {
  LatencyRow row;
  row.name = std::move(name);
  row.summary = summarize(values);
  row.values_ns = std::move(values);
  return row;
}

// The one table of the report, as Markdown rows (the HTML page renders the same numbers).
struct TableRow {
  std::string name;
  std::string cells[7];
};

TableRow table_row(const LatencyRow& l) {
  const Summary& s = l.summary;
  return {l.name,
          {std::to_string(s.count), us(s.p50), us(s.p90), us(s.p99), us(s.p999), us(s.max),
           fmt::format("{:.1f}", s.mean / 1000.0)}};
}

constexpr std::string_view kReadingText =
    "The reading thread waits in read() for the cameras' next pair: from the start of the read to the "
    "pair's arrival on this host. On cameras that keep up it is about one frame period. It is idle time, "
    "not latency: a pair's latency starts at its arrival (capture: arrival -> handed to the graph).";

std::vector<TableRow> table_rows(const LatencyReport& r) {
  std::vector<TableRow> rows;
  auto add = [&rows](const LatencyRow& l) { rows.push_back(table_row(l)); };
  for (const auto& l : r.stages) {
    add(l);
  }
  for (const auto& l : r.end_to_end) {
    add(l);
  }
  return rows;
}

constexpr std::string_view kTableHead[] = {"frames",        "p50 \u00b5s", "p90 \u00b5s", "p99 \u00b5s",
                                           "p99.9 \u00b5s", "max \u00b5s", "mean \u00b5s"};

std::string markdown_table(std::string_view first, const std::vector<TableRow>& rows) {
  std::string s = fmt::format("| {} |", first);
  for (const auto h : kTableHead) {
    s += fmt::format(" {} |", h);
  }
  s += "\n|---|";
  for (std::size_t i = 0; i < std::size(kTableHead); ++i) {
    s += "---:|";
  }
  s += "\n";
  for (const auto& row : rows) {
    s += "| " + row.name + " |";
    for (const auto& c : row.cells) {
      s += " " + c + " |";
    }
    s += "\n";
  }
  return s;
}

std::string html_table(std::string_view first, const std::vector<TableRow>& rows) {
  std::string s = fmt::format("<table>\n<tr><th>{}</th>", svg::escape(first));
  for (const auto h : kTableHead) {
    s += fmt::format("<th>{}</th>", svg::escape(h));
  }
  s += "</tr>\n";
  for (const auto& row : rows) {
    s += "<tr><td>" + svg::escape(row.name) + "</td>";
    for (const auto& c : row.cells) {
      s += "<td class=\"n\">" + c + "</td>";
    }
    s += "</tr>\n";
  }
  return s + "</table>\n";
}

std::string drops_text(const LatencyReport& r) {
  std::size_t total = 0;
  for (std::size_t i = 1; i < e::kDropReasonCount; ++i) {
    total += r.dropped_all[i];
  }
  return total == 0 ? "none" : std::to_string(total);
}

void write_file(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.flush();
  if (!out) {
    throw ReportError("cannot write " + path.string());
  }
}

bool is_previous_report(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    const auto name = entry.path().filename().string();
    if (!entry.is_regular_file() || (name != "report.md" && name != "index.html")) {
      return false;
    }
  }
  return true;
}

}  // namespace

Warmup parse_warmup(std::string_view text) {
  const std::string quoted = fmt::format("'{}'", text);
  if (text.empty()) {
    throw ReportError("warm-up " + quoted + " is empty; expected N (frames) or Xs (seconds)");
  }
  Warmup w;
  if (text.back() == 's') {
    const std::string number(text.substr(0, text.size() - 1));
    char* end = nullptr;
    const double v = std::strtod(number.c_str(), &end);
    if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(v) || v < 0) {
      throw ReportError("warm-up " + quoted + " is not a number of seconds (e.g. 0.5s)");
    }
    w.unit = Warmup::Unit::seconds;
    w.seconds = v;
    return w;
  }
  int64_t n = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || end != text.data() + text.size() || n < 0) {
    throw ReportError("warm-up " + quoted +
                      " is neither a number of frames (e.g. 100) nor seconds (e.g. 0.5s)");
  }
  w.unit = Warmup::Unit::frames;
  w.frames = n;
  return w;
}

LatencyReport make_report(const LatencyLog& log, const Warmup& warmup) {
  LatencyReport r;
  r.log_name = log.name;
  r.source = log.source;
  r.run_mode = log.run_mode;
  r.camera_clock_is_host = log.camera_clock_is_host;
  r.lost = log.lost;
  if (log.records.empty()) {
    throw ReportError(log.name + ": the log holds no frames");
  }

  // Frame order: records are written in the order they finished, which the graph does not fix.
  std::vector<e::LatencyRecord> recs = log.records;
  std::stable_sort(recs.begin(), recs.end(), [](const e::LatencyRecord& a, const e::LatencyRecord& b) {
    return a.frame_id < b.frame_id;
  });
  r.frames_total = recs.size();
  r.first_frame_id = recs.front().frame_id;
  r.last_frame_id = recs.back().frame_id;

  std::size_t skip = 0;
  if (warmup.unit == Warmup::Unit::frames) {
    skip = static_cast<std::size_t>(std::max<int64_t>(warmup.frames, 0));
    if (skip >= recs.size()) {
      throw ReportError(
          fmt::format("the warm-up of {} frames leaves no frames: {} holds {} (set a smaller --warmup)",
                      warmup.frames, log.name, recs.size()));
    }
    r.warmup_text = skip == 0 ? "none" : fmt::format("the first {} frames ({})", skip, ids(recs, 0, skip));
  } else {
    int64_t t0 = e::kNoTime;
    for (const auto& rec : recs) {
      if (rec.arrival_ns != e::kNoTime && (t0 == e::kNoTime || rec.arrival_ns < t0)) {
        t0 = rec.arrival_ns;
      }
    }
    if (t0 == e::kNoTime) {
      throw ReportError(log.name +
                        ": no frame has an arrival time, so a warm-up in seconds cannot be applied "
                        "(give --warmup in frames)");
    }
    const auto limit = t0 + static_cast<int64_t>(std::llround(warmup.seconds * 1e9));
    while (skip < recs.size() && (recs[skip].arrival_ns == e::kNoTime || recs[skip].arrival_ns < limit)) {
      ++skip;
    }
    if (skip >= recs.size()) {
      throw ReportError(
          fmt::format("the warm-up of {} s leaves no frames: every frame of {} arrived within it "
                      "(set a smaller --warmup)",
                      warmup.seconds, log.name));
    }
    r.warmup_text = fmt::format("the first {} s by arrival time ({} frames, {})", warmup.seconds, skip,
                                ids(recs, 0, skip));
  }
  r.frames_warmup = skip;

  for (std::size_t i = 0; i < recs.size(); ++i) {
    const auto d = static_cast<std::size_t>(recs[i].drop);
    if (d >= e::kDropReasonCount) {
      continue;
    }
    ++r.dropped_all[d];
    if (i >= skip) {
      ++r.dropped_after[d];
    }
  }

  // Per stage and end to end, over the measured frames.
  std::array<std::vector<int64_t>, e::kStageCount> per_stage;
  std::vector<int64_t> arrival_to_output;
  std::vector<int64_t> camera_to_output;
  bool all_arrivals = true;
  for (std::size_t i = skip; i < recs.size(); ++i) {
    all_arrivals = all_arrivals && recs[i].arrival_ns != e::kNoTime;
  }
  r.time_is_frame_index = !all_arrivals;
  const int64_t t_ref = all_arrivals ? recs[skip].arrival_ns : 0;
  for (std::size_t i = skip; i < recs.size(); ++i) {
    const auto& rec = recs[i];
    const double t =
        all_arrivals ? static_cast<double>(rec.arrival_ns - t_ref) / 1e9 : static_cast<double>(i - skip);
    r.time_s.push_back(t);
    r.mode.push_back(static_cast<uint8_t>(rec.drop == e::DropReason::none ? rec.mode : e::Mode::none));
    if (rec.drop != e::DropReason::none) {
      continue;
    }
    ++r.frames_measured;
    if (static_cast<std::size_t>(rec.mode) < e::kModeCount) {
      ++r.modes[static_cast<std::size_t>(rec.mode)];
    }
    for (std::size_t s = 0; s < e::kStageCount; ++s) {
      if (const auto ns = rec.stage_ns(e::stage_at(s))) {
        per_stage[s].push_back(*ns);
      }
    }
    if (rec.arrival_ns != e::kNoTime && rec.output_ns != e::kNoTime) {
      arrival_to_output.push_back(rec.output_ns - rec.arrival_ns);
      r.e2e_time_s.push_back(t);
      r.e2e_us.push_back(static_cast<double>(rec.output_ns - rec.arrival_ns) / 1000.0);
    }
    if (log.camera_clock_is_host && rec.camera_ns != e::kNoTime && rec.output_ns != e::kNoTime) {
      camera_to_output.push_back(rec.output_ns - rec.camera_ns);
    }
  }
  for (std::size_t s = 0; s < e::kStageCount; ++s) {
    if (per_stage[s].empty()) {
      continue;
    }
    auto row = make_row(std::string(e::stage_name(e::stage_at(s))), std::move(per_stage[s]));
    (e::stage_at(s) == e::Stage::wait ? r.reading : r.stages).push_back(std::move(row));
  }
  r.log_version = log.version;
  if (log.version < 2 && log.run_mode == e::RunMode::live) {
    r.capture_note =
        "This log is of version 1: on live cameras its capture stage runs from the start of the read and so "
        "holds the reading thread's wait for the pair (about one frame period), which is not latency. Logs "
        "of "
        "version 2 report that wait apart.";
  }
  r.end_to_end.push_back(make_row(std::string(kArrivalToOutput), std::move(arrival_to_output)));
  if (log.camera_clock_is_host) {
    r.end_to_end.push_back(make_row(std::string(kCameraToOutput), std::move(camera_to_output)));
  } else {
    r.end_to_end_note =
        "camera -> output is not computed: this log's camera timestamps are on the camera's clock "
        "(camera_clock=camera), not comparable with the host's output time.";
  }
  return r;
}

std::string report_markdown(const LatencyReport& r) {
  std::string s = "# headtrack latency report\n\n";
  s += fmt::format("- log: `{}`\n", r.log_name);
  if (!r.source.empty()) {
    s += fmt::format("- source: {}\n", r.source);
  }
  s += fmt::format("- run mode: {}; camera clock: {}\n", e::run_mode_name(r.run_mode),
                   r.camera_clock_is_host ? "host steady clock" : "the camera's own");
  s += fmt::format("- frames in the log: {} (ids {}..{})\n", r.frames_total, r.first_frame_id,
                   r.last_frame_id);
  s += fmt::format("- warm-up left out: {}\n", r.warmup_text);
  s += fmt::format("- measured: {} frames after the warm-up that were not dropped\n", r.frames_measured);
  s += fmt::format("- records lost by the log writer (ring full): {}\n\n", r.lost);

  s += "## Latency per stage and end to end (steady clock; nearest-rank percentiles)\n\n" +
       markdown_table("stage", table_rows(r));
  if (!r.end_to_end_note.empty()) {
    s += "\n" + r.end_to_end_note + "\n";
  }
  if (!r.capture_note.empty()) {
    s += "\n" + r.capture_note + "\n";
  }
  if (!r.reading.empty()) {
    std::vector<TableRow> rows;
    for (const auto& l : r.reading) {
      rows.push_back(table_row(l));
    }
    s += "\n## The reading thread's wait for the next pair (not latency)\n\n" + std::string(kReadingText) +
         "\n\n" + markdown_table("", rows);
  }

  s += "\n## Dropped frames\n\n";
  if (drops_text(r) == "none") {
    s += "No frame was dropped.\n";
  } else {
    s += "| reason | all frames | after warm-up |\n|---|---:|---:|\n";
    for (std::size_t i = 1; i < e::kDropReasonCount; ++i) {
      s += fmt::format("| {} | {} | {} |\n", e::drop_reason_name(static_cast<e::DropReason>(i)),
                       r.dropped_all[i], r.dropped_after[i]);
    }
  }
  s += "\n## Tracker mode of the measured frames\n\n| mode | frames |\n|---|---:|\n";
  for (std::size_t i = 0; i < e::kModeCount; ++i) {
    s += fmt::format("| {} | {} |\n", e::mode_name(static_cast<e::Mode>(i)), r.modes[i]);
  }
  return s;
}

std::string report_html(const LatencyReport& r) {
  using svg::escape;
  std::string s =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>headtrack latency "
      "report</title>\n"
      "<style>\nbody{font-family:sans-serif;margin:2em;color:#222}\ntable{border-collapse:collapse}\n"
      "td,th{border:1px solid #ccc;padding:3px "
      "8px}\ntd.n{text-align:right;font-variant-numeric:tabular-nums}\n"
      "svg.plot{display:block;margin:1em 0;border:1px solid #eee}\n</style>\n</head>\n<body>\n"
      "<h1>headtrack latency report</h1>\n<ul>\n";
  s += fmt::format("<li>log: <code>{}</code></li>\n", escape(r.log_name));
  if (!r.source.empty()) {
    s += fmt::format("<li>source: {}</li>\n", escape(r.source));
  }
  s += fmt::format("<li>run mode: {}; camera clock: {}</li>\n", e::run_mode_name(r.run_mode),
                   r.camera_clock_is_host ? "host steady clock" : "the camera's own");
  s += fmt::format("<li>frames in the log: {} (ids {}..{})</li>\n", r.frames_total, r.first_frame_id,
                   r.last_frame_id);
  s += fmt::format("<li>warm-up left out: {}</li>\n", escape(r.warmup_text));
  s += fmt::format("<li>measured: {} frames after the warm-up that were not dropped</li>\n",
                   r.frames_measured);
  s += fmt::format("<li>records lost by the log writer (ring full): {}</li>\n</ul>\n", r.lost);

  s += "<h2>Latency per stage and end to end</h2>\n" + html_table("stage", table_rows(r));
  if (!r.end_to_end_note.empty()) {
    s += "<p>" + escape(r.end_to_end_note) + "</p>\n";
  }
  if (!r.capture_note.empty()) {
    s += "<p>" + escape(r.capture_note) + "</p>\n";
  }
  // Every stage and the end-to-end rows side by side, on one scale.
  std::vector<svg::PercentileBar> bars;
  for (const auto* rows : {&r.stages, &r.end_to_end}) {
    for (const auto& l : *rows) {
      if (l.summary.count > 0) {
        bars.push_back({l.name, l.summary.p50, l.summary.p99});
      }
    }
  }
  s += "<h2>Every stage on one scale</h2>\n";
  s += svg::percentile_bars("p50 and p99 of every stage and end to end", bars);
  if (!r.reading.empty()) {
    std::vector<TableRow> rows;
    for (const auto& l : r.reading) {
      rows.push_back(table_row(l));
    }
    s += "<h2>The reading thread's wait for the next pair (not latency)</h2>\n<p>" + escape(kReadingText) +
         "</p>\n" + html_table("", rows);
  }

  s += "<h2>Dropped frames</h2>\n";
  if (drops_text(r) == "none") {
    s += "<p>No frame was dropped.</p>\n";
  } else {
    s += "<table>\n<tr><th>reason</th><th>all frames</th><th>after warm-up</th></tr>\n";
    for (std::size_t i = 1; i < e::kDropReasonCount; ++i) {
      s += fmt::format("<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>\n",
                       e::drop_reason_name(static_cast<e::DropReason>(i)), r.dropped_all[i],
                       r.dropped_after[i]);
    }
    s += "</table>\n";
  }

  const std::string_view x_label = r.time_is_frame_index ? "frame (after warm-up)" : "time since warm-up (s)";
  s += "<h2>End-to-end latency over time</h2>\n";
  s += svg::line_plot("arrival -> output", r.e2e_time_s, r.e2e_us, x_label, "latency (\u00b5s)");
  s += "<h2>Tracker mode over time</h2>\n";
  std::array<std::string_view, e::kModeCount> mode_names{};
  for (std::size_t i = 0; i < e::kModeCount; ++i) {
    mode_names[i] = e::mode_name(static_cast<e::Mode>(i));
  }
  s += svg::level_strip("mode (none: dropped or not yet processed)", r.time_s, r.mode, mode_names, x_label);
  s += "<h2>Latency histograms</h2>\n";
  for (const auto& row : r.end_to_end) {
    s += svg::histogram(row.name, row.values_ns);
  }
  for (const auto& row : r.stages) {
    s += svg::histogram(row.name, row.values_ns);
  }
  for (const auto& row : r.reading) {
    s += svg::histogram(row.name + " (the reading thread's wait, not latency)", row.values_ns);
  }
  s += "</body>\n</html>\n";
  return s;
}

void write_report(const LatencyReport& report, const fs::path& dir_in) {
  if (dir_in.empty()) {
    throw ReportError("no output folder given");
  }
  const fs::path dir = dir_in.filename().empty() ? dir_in.parent_path() : dir_in;  // "out/" -> "out"
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw ReportError(dir.string() + " exists and is not a folder");
    }
    if (!is_previous_report(dir)) {
      throw ReportError(dir.string() +
                        " exists and holds files other than a previous report; "
                        "choose another --out folder");
    }
  }
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (!fs::is_directory(parent)) {
    throw ReportError("cannot create the folder " + parent.string());
  }
  const std::string stem = dir.filename().string();
  const fs::path tmp = parent / fmt::format(".{}.tmp.{}", stem, ::getpid());
  const fs::path old = parent / fmt::format(".{}.old.{}", stem, ::getpid());
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec)) {
    throw ReportError("cannot create " + tmp.string() + ": " + ec.message());
  }
  try {
    write_file(tmp / "report.md", report_markdown(report));
    write_file(tmp / "index.html", report_html(report));
    // Swap: the old report moves aside, the new one moves in, the old one goes.
    const bool had_old = fs::exists(dir);
    if (had_old) {
      fs::rename(dir, old, ec);
      if (ec) {
        throw ReportError("cannot move the previous report " + dir.string() + " aside: " + ec.message());
      }
    }
    fs::rename(tmp, dir, ec);
    if (ec) {
      const std::string why = ec.message();
      if (had_old) {
        fs::rename(old, dir, ec);
      }
      throw ReportError("cannot rename " + tmp.string() + " to " + dir.string() + ": " + why);
    }
    if (had_old) {
      fs::remove_all(old, ec);
    }
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace headtrack::profiling
