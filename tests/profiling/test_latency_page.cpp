// The latency report's page as a reader sees it: rendered by headless Chromium, the chart that compares
// every stage's p50 and p99 on one scale shows one bar pair per stage and end-to-end row, the longer the
// larger (one scale for all), and the reading thread's wait is not among them.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "profiling/latency_report.hpp"
#include "support/test_support.hpp"
#include "synthetic_log.hpp"

namespace headtrack::profiling {
namespace {

namespace fs = std::filesystem;

// Runs of consecutive image rows (within [y0, y1]) holding a pixel of either colour (BGR): each is one bar
// (a p50 bar lies inside its p99 bar, and may cover the p99 colour on its middle rows).
struct Bar {
  int top, bottom;
  int right;  // the rightmost pixel of the first colour in the run
};
std::vector<Bar> runs_of(const cv::Mat& img, const cv::Vec3b& colour, const cv::Vec3b& inner, int y0,
                         int y1) {
  std::vector<Bar> runs;
  bool in = false;
  for (int y = y0; y <= y1; ++y) {
    int right = -1;
    bool any = false;
    for (int x = 0; x < img.cols; ++x) {
      const auto& px = img.at<cv::Vec3b>(y, x);
      if (px == colour) right = x;
      any = any || px == colour || px == inner;
    }
    if (any && !in) runs.push_back({y, y, right});
    if (any) {
      runs.back().bottom = y;
      runs.back().right = std::max(runs.back().right, right);
    }
    in = any;
  }
  return runs;
}

TEST(LatencyPage, ChromiumShowsEveryStageOnOneScale) {
  if (test::run_command("command -v chromium >/dev/null").status != 0)
    GTEST_SKIP() << "no chromium here (scripts/deps installs Debian's chromium)";
  test::TempDir dir;
  LatencyLog log;
  log.name = "synthetic.csv";
  log.camera_clock_is_host = true;
  log.run_mode = engine::RunMode::live;
  log.records = test::synthetic_records(300, -250, 4'000'000);
  const LatencyReport report = make_report(log, parse_warmup("50"));
  write_report(report, dir.path() / "report");
  const fs::path shot = dir.path() / "page.png";
  const auto r = test::run_command(
      "chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
      "--user-data-dir=" +
      (dir.path() / "profile").string() + " --screenshot=" + shot.string() +
      " --window-size=1000,1400 file://" + (dir.path() / "report" / "index.html").string());
  ASSERT_TRUE(fs::is_regular_file(shot)) << r.output;
  const cv::Mat page = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(page.empty());

  // The chart's colours (svg_plot.cpp): p99 #f2b27a, p50 #2e7be6; the p99 colour is the chart's alone.
  const cv::Vec3b p99(0x7a, 0xb2, 0xf2), p50(0xe6, 0x7b, 0x2e);
  // The chart's rows: from the first to the last row with its p99 colour.
  int y0 = page.rows, y1 = -1;
  for (int y = 0; y < page.rows; ++y)
    for (int x = 0; x < page.cols; ++x)
      if (page.at<cv::Vec3b>(y, x) == p99) {
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  ASSERT_GE(y1, y0) << "no p99 bar on the page";
  const auto bars = runs_of(page, p99, p50, y0, y1);
  const std::size_t rows = report.stages.size() + report.end_to_end.size();
  ASSERT_EQ(bars.size(), rows + 1) << "a p99 bar per row, and the legend's swatch";
  // The legend first, then the rows in the report's order: stages, then end to end.
  std::vector<int64_t> p99s;
  for (const auto* list : {&report.stages, &report.end_to_end})
    for (const auto& row : *list) p99s.push_back(row.summary.p99);
  for (std::size_t i = 0; i < rows; ++i) {
    const Bar& bar = bars[i + 1];
    // The p50 bar lies inside its p99 bar.
    bool has_p50 = false;
    for (int y = bar.top; y <= bar.bottom && !has_p50; ++y)
      for (int x = 0; x < page.cols && !has_p50; ++x) has_p50 = page.at<cv::Vec3b>(y, x) == p50;
    EXPECT_TRUE(has_p50) << "row " << i;
    // One scale: a larger p99 ends further right.
    for (std::size_t j = 0; j < rows; ++j) {
      if (p99s[i] < p99s[j]) {
        EXPECT_LE(bar.right, bars[j + 1].right) << "rows " << i << " and " << j;
      }
    }
  }
  // The stages of the synthetic log grow from the first to the last, so the bars do too.
  EXPECT_LT(bars[1].right, bars[report.stages.size()].right);
}

}  // namespace
}  // namespace headtrack::profiling
