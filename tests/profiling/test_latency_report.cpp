#include "profiling/latency_report.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "support/test_support.hpp"
#include "synthetic_log.hpp"

namespace headtrack::profiling {
namespace {

namespace e = headtrack::engine;
namespace fs = std::filesystem;

constexpr int kFrames = 200;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) {
    ++n;
  }
  return n;
}

LatencyLog synthetic_log(bool host_clock = true) {
  LatencyLog log;
  log.name = "synthetic.csv";
  log.camera_clock_is_host = host_clock;
  log.run_mode = e::RunMode::live;
  log.records = test::synthetic_records(kFrames);
  log.lost = 3;
  return log;
}

// The measured frames of the synthetic log after a warm-up of `skip` frames, per its definition.
std::vector<int> measured_frames(int skip) {
  std::vector<int> ids;
  for (int i = skip; i < kFrames; ++i) {
    if (i % 10 != 5) {
      ids.push_back(i);
    }
  }
  return ids;
}

TEST(LatencyReport, PerStageAndEndToEndPercentilesAfterWarmup) {
  Warmup w;
  w.frames = 50;
  const LatencyReport r = make_report(synthetic_log(), w);
  EXPECT_EQ(r.frames_total, 200u);
  EXPECT_EQ(r.frames_warmup, 50u);
  EXPECT_EQ(r.warmup_text, "the first 50 frames (ids 0..49)");
  const auto ids = measured_frames(50);
  EXPECT_EQ(r.frames_measured, ids.size());
  ASSERT_EQ(r.stages.size(), test::kTimedStageCount);
  EXPECT_TRUE(r.reading.empty()) << "no wait stamped, no wait reported";
  for (std::size_t s = 0; s < test::kTimedStageCount; ++s) {
    std::vector<int64_t> expected;
    for (const int i : ids) {
      expected.push_back(static_cast<int64_t>(s + 1) * 1000 + (i % 7) * 10);
    }
    EXPECT_EQ(r.stages[s].name, e::stage_name(test::timed_stage(s)));
    const Summary want = summarize(expected);
    EXPECT_EQ(r.stages[s].summary.count, want.count);
    EXPECT_EQ(r.stages[s].summary.p50, want.p50);
    EXPECT_EQ(r.stages[s].summary.p99, want.p99);
    EXPECT_EQ(r.stages[s].summary.p999, want.p999);
    EXPECT_EQ(r.stages[s].summary.max, static_cast<int64_t>(s + 1) * 1000 + 60);
  }
  ASSERT_EQ(r.end_to_end.size(), 2u);
  std::vector<int64_t> arrival;
  for (const int i : ids) {
    arrival.push_back(45000 + 90 * (i % 7) + 500);
  }
  const Summary a = summarize(arrival);
  EXPECT_EQ(r.end_to_end[0].summary.p50, a.p50);
  EXPECT_EQ(r.end_to_end[0].summary.p90, a.p90);
  EXPECT_EQ(r.end_to_end[0].summary.max, 45000 + 540 + 500);
  EXPECT_EQ(r.end_to_end[1].summary.max, 45000 + 540 + 500 + 250) << "camera -> output";
  EXPECT_EQ(r.end_to_end[1].summary.count, ids.size());

  // Drops by reason over all frames and after the warm-up.
  EXPECT_EQ(r.dropped_all[static_cast<int>(e::DropReason::pool_empty)], 7u);
  EXPECT_EQ(r.dropped_all[static_cast<int>(e::DropReason::no_token)], 13u);
  EXPECT_EQ(r.dropped_after[static_cast<int>(e::DropReason::pool_empty)], 5u);
  EXPECT_EQ(r.dropped_after[static_cast<int>(e::DropReason::no_token)], 10u);
  EXPECT_EQ(r.modes[static_cast<int>(e::Mode::track)], ids.size());
  EXPECT_EQ(r.modes[static_cast<int>(e::Mode::recognize)], 0u);
  EXPECT_EQ(r.mode.size(), 150u);
  EXPECT_EQ(r.e2e_us.size(), ids.size());
}

TEST(LatencyReport, WarmupInSecondsAndNone) {
  const auto log = synthetic_log();
  const auto secs = make_report(log, parse_warmup("0.05s"));
  EXPECT_EQ(secs.frames_warmup, 50u) << "frames arrive 1 ms apart";
  EXPECT_NE(secs.warmup_text.find("0.05 s"), std::string::npos) << secs.warmup_text;
  const auto none = make_report(log, parse_warmup("0"));
  EXPECT_EQ(none.frames_warmup, 0u);
  EXPECT_EQ(none.warmup_text, "none");
  EXPECT_EQ(none.modes[static_cast<int>(e::Mode::recognize)], 18u);  // 0..19 less 5 and 15
}

TEST(LatencyReport, CameraClockOfTheCameraHasNoCameraToOutputRow) {
  const auto r = make_report(synthetic_log(false), parse_warmup("10"));
  ASSERT_EQ(r.end_to_end.size(), 1u);
  EXPECT_NE(r.end_to_end_note.find("camera_clock=camera"), std::string::npos);
  EXPECT_NE(report_markdown(r).find("camera -> output is not computed"), std::string::npos);
}

TEST(LatencyReport, BadWarmups) {
  EXPECT_THROW(parse_warmup(""), ReportError);
  EXPECT_THROW(parse_warmup("abc"), ReportError);
  EXPECT_THROW(parse_warmup("-3"), ReportError);
  EXPECT_THROW(parse_warmup("s"), ReportError);
  EXPECT_THROW(parse_warmup("1.5"), ReportError);
  EXPECT_EQ(parse_warmup("12").frames, 12);
  EXPECT_DOUBLE_EQ(parse_warmup("1.5s").seconds, 1.5);
  try {
    make_report(synthetic_log(), parse_warmup("200"));
    FAIL();
  } catch (const ReportError& err) {
    EXPECT_NE(std::string(err.what()).find("leaves no frames"), std::string::npos) << err.what();
  }
  EXPECT_THROW(make_report(synthetic_log(), parse_warmup("10s")), ReportError);
  LatencyLog empty;
  empty.name = "empty.csv";
  EXPECT_THROW(make_report(empty, Warmup{}), ReportError);
}

TEST(LatencyReport, MarkdownStatesWarmupTableAndDrops) {
  const auto r = make_report(synthetic_log(), parse_warmup("50"));
  const std::string md = report_markdown(r);
  EXPECT_NE(md.find("warm-up left out: the first 50 frames (ids 0..49)"), std::string::npos) << md;
  EXPECT_NE(md.find("records lost by the log writer (ring full): 3"), std::string::npos);
  const auto& cap = r.stages[0].summary;
  const auto us = [](int64_t ns) { return fmt::format("{:.1f}", static_cast<double>(ns) / 1000.0); };
  EXPECT_NE(md.find(fmt::format("| capture | {} | {} | {} | {} | {} | {} |", cap.count, us(cap.p50),
                                us(cap.p90), us(cap.p99), us(cap.p999), us(cap.max))),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| pool_empty | 7 | 5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| no_token | 13 | 10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| end to end: arrival -> output |"), std::string::npos);
  EXPECT_NE(md.find("| end to end: camera -> output |"), std::string::npos);
}

TEST(LatencyReport, HtmlHasTheSvgPlotsAndNoNetworkReferences) {
  const auto r = make_report(synthetic_log(), parse_warmup("50"));
  const std::string html = report_html(r);
  // A histogram per stage and per end-to-end row, the latency over time, the mode over time, and the chart
  // of every stage on one scale.
  EXPECT_EQ(count(html, "<svg"), test::kTimedStageCount + 2 + 2 + 1);
  EXPECT_EQ(count(html, "<svg"), count(html, "</svg>"));
  EXPECT_NE(html.find("<polyline"), std::string::npos);
  EXPECT_NE(html.find(">track<"), std::string::npos) << "mode legend";
  for (const char* banned : {"http://", "https://", "<script", "<link", "@import", "url(", "src="}) {
    EXPECT_EQ(html.find(banned), std::string::npos) << banned;
  }
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
}

TEST(LatencyReport, WriteReportIsAtomicAndReplacesOnlyAPreviousReport) {
  test::TempDir dir;
  const auto r = make_report(synthetic_log(), parse_warmup("50"));
  const fs::path out = dir.path() / "reports" / "run1";
  write_report(r, out);
  EXPECT_TRUE(fs::is_regular_file(out / "report.md"));
  EXPECT_TRUE(fs::is_regular_file(out / "index.html"));
  EXPECT_EQ(slurp(out / "report.md"), report_markdown(r));
  // Again: the previous report is replaced whole.
  const auto r2 = make_report(synthetic_log(), parse_warmup("0"));
  write_report(r2, out);
  EXPECT_EQ(slurp(out / "report.md"), report_markdown(r2));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& ent : fs::directory_iterator(out.parent_path())) {
    ++entries;
  }
  EXPECT_EQ(entries, 1u) << "no temporary or old folders left";
  // A folder with other files is not touched.
  const fs::path other = dir.path() / "other";
  fs::create_directory(other);
  { std::ofstream(other / "notes.txt") << "mine"; }
  EXPECT_THROW(write_report(r, other), ReportError);
  EXPECT_EQ(slurp(other / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(other / "report.md"));
  // A file where the folder should be.
  { std::ofstream(dir.path() / "afile") << "x"; }
  EXPECT_THROW(write_report(r, dir.path() / "afile"), ReportError);
}

// The command line, end to end: exit codes and messages.
class LatencyReportCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(test::headtrack_binary())) {
      GTEST_FAIL() << "headtrack not built: " << test::headtrack_binary();
    }
    log_ = dir_.path() / "latency.csv";
    test::write_log(log_, test::synthetic_records(kFrames));
  }
  test::CommandResult run(const std::string& args) {
    return test::run_command(test::headtrack_binary().string() + " latency-report " + args);
  }
  test::TempDir dir_;
  fs::path log_;
};

TEST_F(LatencyReportCli, WritesTheReport) {
  const auto out = dir_.path() / "report";
  const auto res = run(log_.string() + " --out " + out.string() + " --warmup 50");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("warm-up left out: the first 50 frames"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("| tracker |"), std::string::npos) << res.output;
  EXPECT_TRUE(fs::is_regular_file(out / "report.md"));
  EXPECT_TRUE(fs::is_regular_file(out / "index.html"));
}

TEST_F(LatencyReportCli, ErrorsNameTheFileOrFlag) {
  const auto out = dir_.path() / "report";
  auto res = run((dir_.path() / "missing.csv").string() + " --out " + out.string());
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("headtrack: error: "), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("missing.csv: no such file"), std::string::npos) << res.output;

  const auto corrupt = dir_.path() / "corrupt.csv";
  { std::ofstream(corrupt) << "garbage\n"; }
  res = run(corrupt.string() + " --out " + out.string());
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("corrupt.csv:1: not a headtrack latency log"), std::string::npos) << res.output;

  res = run(log_.string() + " --out " + out.string() + " --warmup soon");
  EXPECT_EQ(res.status, 2);  // a usage error
  EXPECT_NE(res.output.find("--warmup"), std::string::npos) << res.output;

  res = run(log_.string() + " --out " + out.string() + " --warmup 5000");
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("leaves no frames"), std::string::npos) << res.output;

  res = run(log_.string());
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("--out"), std::string::npos) << res.output;
  EXPECT_FALSE(fs::exists(out)) << "no output after an error";
}

// The wait for the next pair (live) is the reading thread's idle time: reported apart, never as a stage,
// and not in the chart of the stages.
TEST(LatencyReport, TheReadingThreadsWaitIsReportedApart) {
  LatencyLog log = synthetic_log();
  log.records = test::synthetic_records(kFrames, -250, 4'900'000);  // a 200 fps camera's period, nearly
  const auto r = make_report(log, parse_warmup("50"));
  ASSERT_EQ(r.stages.size(), test::kTimedStageCount);
  for (const auto& row : r.stages) EXPECT_NE(row.name, "wait");
  ASSERT_EQ(r.reading.size(), 1u);
  EXPECT_EQ(r.reading[0].name, "wait");
  EXPECT_EQ(r.reading[0].summary.p50, 4'900'000);
  EXPECT_EQ(r.end_to_end[0].summary.max, 45000 + 540 + 500) << "arrival -> output holds no wait";
  const std::string md = report_markdown(r);
  EXPECT_NE(md.find("## The reading thread's wait for the next pair (not latency)"), std::string::npos) << md;
  EXPECT_NE(md.find("| wait | "), std::string::npos) << md;
  const std::string html = report_html(r);
  EXPECT_NE(html.find("The reading thread's wait for the next pair"), std::string::npos);
  EXPECT_EQ(count(html, "data-row=\"wait\""), 0u) << "the wait is not in the chart of the stages";
}

// The chart of every stage on one scale: a p50 and a p99 bar per stage and end-to-end row, their lengths
// growing with the values on one logarithmic axis.
TEST(LatencyReport, OneChartComparesEveryStageOnOneScale) {
  const auto r = make_report(synthetic_log(), parse_warmup("50"));
  const std::string html = report_html(r);
  EXPECT_NE(html.find("<h2>Every stage on one scale</h2>"), std::string::npos);
  struct Bar {
    double us, width;
  };
  std::map<std::string, std::map<std::string, Bar>> bars;  // row -> class -> bar
  const std::regex rect(
      R"re(<rect class="(p50|p99)" data-row="([^"]+)" data-us="([\d.]+)" x="[\d.]+" y="[\d.]+" width="([\d.]+)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), rect); it != std::sregex_iterator(); ++it) {
    const std::string name = std::regex_replace((*it)[2].str(), std::regex("&gt;"), ">");  // HTML-escaped
    bars[name][(*it)[1].str()] = {std::stod((*it)[3].str()), std::stod((*it)[4].str())};
  }
  ASSERT_EQ(bars.size(), r.stages.size() + r.end_to_end.size());
  std::vector<Bar> all;
  for (const auto* rows : {&r.stages, &r.end_to_end}) {
    for (const auto& row : *rows) {
      ASSERT_TRUE(bars.count(row.name)) << row.name;
      const Bar p50 = bars[row.name]["p50"], p99 = bars[row.name]["p99"];
      EXPECT_NEAR(p50.us, static_cast<double>(row.summary.p50) / 1000.0, 1e-3) << row.name;
      EXPECT_NEAR(p99.us, static_cast<double>(row.summary.p99) / 1000.0, 1e-3) << row.name;
      EXPECT_LE(p50.width, p99.width) << row.name;
      all.push_back(p50);
      all.push_back(p99);
    }
  }
  // One scale: a larger value never has a shorter bar, in any row; on a log axis equal ratios are equal
  // steps (tracker p50 / capture p50 against their widths).
  for (const Bar& a : all)
    for (const Bar& b : all)
      if (a.us < b.us) {
        EXPECT_LE(a.width, b.width + 1e-6) << a.us << " us against " << b.us << " us";
      }
}

// Logs of version 1 (before the wait stage) still read; a live one says that its capture holds the wait.
TEST(LatencyReport, Version1LogsStillRead) {
  std::string cols = "frame_id,camera_ns,arrival_ns";
  for (std::size_t s = 1; s < e::kStageCount; ++s) {
    const std::string n(e::stage_name(e::stage_at(s)));
    cols += "," + n + "_start_ns," + n + "_end_ns";
  }
  cols += ",output_ns,mode,drop";
  std::string text = "# headtrack latency log v1\n# run_mode=live\n# camera_clock=host\n" + cols + "\n";
  for (int i = 0; i < 20; ++i) {
    const int64_t t = 1'000'000 * (i + 1);
    text += std::to_string(i) + "," + std::to_string(t - 100) + "," + std::to_string(t);
    for (std::size_t s = 1; s < e::kStageCount; ++s)
      text += "," + std::to_string(t + 1000 * static_cast<int64_t>(s - 1)) + "," +
              std::to_string(t + 1000 * static_cast<int64_t>(s));
    text += "," + std::to_string(t + 10000) + ",track,\n";
  }
  text += "# end records=20 lost=0\n";
  std::istringstream in(text);
  const LatencyLog log = parse_latency_log(in, "old.csv");
  EXPECT_EQ(log.version, 1);
  ASSERT_EQ(log.records.size(), 20u);
  EXPECT_FALSE(log.records[0].has_stage(e::Stage::wait));
  EXPECT_TRUE(log.records[0].has_stage(e::Stage::capture));
  const auto r = make_report(log, parse_warmup("0"));
  EXPECT_NE(r.capture_note.find("version 1"), std::string::npos);
  EXPECT_NE(report_markdown(r).find("holds the reading thread's wait"), std::string::npos);
  std::istringstream v3("# headtrack latency log v3\n");
  EXPECT_THROW(parse_latency_log(v3, "new.csv"), LatencyLogError);
}

}  // namespace
}  // namespace headtrack::profiling
