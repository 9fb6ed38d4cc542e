#include "engine/core/latency_log.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "support/test_support.hpp"

namespace headtrack::engine {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    out.push_back(line);
  }
  return out;
}

std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) {
    ++n;
  }
  return n;
}

TEST(LatencyRecord, StageListNamesAndParsing) {
  EXPECT_EQ(kStageCount, 10u);
  EXPECT_EQ(stage_name(Stage::wait), "wait");
  EXPECT_EQ(stage_name(Stage::capture), "capture");
  EXPECT_EQ(stage_name(Stage::pyramid_r), "pyramid_r");
  EXPECT_EQ(stage_name(Stage::output), "output");
  for (std::size_t i = 0; i < kStageCount; ++i) {
    EXPECT_EQ(parse_stage(stage_name(stage_at(i))), stage_at(i));
  }
  EXPECT_FALSE(parse_stage("nonsense"));
  EXPECT_EQ(parse_mode("track"), Mode::track);
  EXPECT_FALSE(parse_mode("tracking"));
  EXPECT_EQ(parse_drop_reason(""), DropReason::none);
  EXPECT_EQ(parse_drop_reason("no_token"), DropReason::no_token);
  EXPECT_FALSE(parse_drop_reason("why"));
  static_assert(std::is_trivially_copyable_v<LatencyRecord>);
}

TEST(LatencyRecord, ScopedStageStampsStartAndEnd) {
  LatencyRecord r;
  EXPECT_FALSE(r.stage_ns(Stage::rectify_l));
  {
    ScopedStage s(r, Stage::rectify_l);
    EXPECT_NE(r.start_ns[index_of(Stage::rectify_l)], kNoTime);
    EXPECT_EQ(r.end_ns[index_of(Stage::rectify_l)], kNoTime);
  }
  ASSERT_TRUE(r.stage_ns(Stage::rectify_l));
  EXPECT_GE(*r.stage_ns(Stage::rectify_l), 0);
  EXPECT_FALSE(r.has_stage(Stage::rectify_r));
}

TEST(LatencyLog, ColumnsFollowTheStageList) {
  const std::string cols = latency_log_columns();
  EXPECT_EQ(
      cols.rfind("frame_id,camera_ns,arrival_ns,wait_start_ns,wait_end_ns,capture_start_ns,capture_end_ns,"
                 "shading_l_start_ns",
                 0),
      0u);
  EXPECT_NE(cols.find(",tracker_start_ns,tracker_end_ns,output_start_ns,output_end_ns,output_ns,mode,drop"),
            std::string::npos);
}

TEST(LatencyLog, WritesRowsUnderATemporaryNameAndRenamesAtClose) {
  test::TempDir dir;
  const fs::path file = dir.path() / "latency.csv";
  LatencyLogOptions opts;
  opts.run_mode = RunMode::live;
  opts.camera_clock_is_host = true;
  opts.source = "recording:/x\nwith a newline";
  LatencyLogWriter w(file, opts);
  EXPECT_FALSE(fs::exists(file)) << "nothing under the final name before close()";
  EXPECT_EQ(files_in(dir.path()), 1u) << "the temporary file";
  LatencyRecord a;
  a.frame_id = 7;
  a.camera_ns = 1000;
  a.arrival_ns = 2000;
  a.stamp_start(Stage::capture, 2100);
  a.stamp_end(Stage::capture, 2300);
  a.stamp_start(Stage::tracker, 5000);
  a.stamp_end(Stage::tracker, 6000);
  a.output_ns = 7000;
  a.mode = Mode::track;
  LatencyRecord b;
  b.frame_id = 8;
  b.arrival_ns = 3000;
  b.drop = DropReason::no_token;
  EXPECT_TRUE(w.submit(a));
  EXPECT_TRUE(w.submit(b));
  const auto stats = w.close();
  EXPECT_EQ(stats.written, 2u);
  EXPECT_EQ(stats.lost, 0u);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_EQ(files_in(dir.path()), 1u) << "no temporary file left";
  const auto lines = lines_of(slurp(file));
  ASSERT_EQ(lines.size(), 8u);
  EXPECT_EQ(lines[0], kLatencyLogMagic);
  EXPECT_EQ(lines[1], "# run_mode=live");
  EXPECT_EQ(lines[2], "# camera_clock=host");
  EXPECT_EQ(lines[3], "# source=recording:/x with a newline");
  EXPECT_EQ(lines[4], latency_log_columns());
  // wait empty, capture stamped, shading..pyramid (6 stages) empty, tracker stamped, output stage empty.
  EXPECT_EQ(lines[5], "7,1000,2000,,,2100,2300,,,,,,,,,,,,,5000,6000,,,7000,track,");
  EXPECT_EQ(lines[6], "8,,3000,,,,,,,,,,,,,,,,,,,,,,none,no_token");
  EXPECT_EQ(lines[7], "# end records=2 lost=0");
}

TEST(LatencyLog, ReplacesAnExistingFileOnlyAtClose) {
  test::TempDir dir;
  const fs::path file = dir.path() / "latency.csv";
  { std::ofstream(file) << "old\n"; }
  LatencyLogWriter w(file);
  LatencyRecord r;
  r.frame_id = 1;
  w.submit(r);
  EXPECT_EQ(slurp(file), "old\n");
  w.close();
  EXPECT_NE(slurp(file).find("# end records=1 lost=0"), std::string::npos);
}

TEST(LatencyLog, WithoutCloseTheTemporaryFileIsRemoved) {
  test::TempDir dir;
  const fs::path file = dir.path() / "latency.csv";
  {
    LatencyLogWriter w(file);
    LatencyRecord r;
    r.frame_id = 1;
    w.submit(r);
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_EQ(files_in(dir.path()), 0u);
}

TEST(LatencyLog, CountsRecordsLostWhenTheWriterFallsBehind) {
  test::TempDir dir;
  const fs::path file = dir.path() / "latency.csv";
  LatencyLogOptions opts;
  opts.ring_capacity = 16;
  opts.drain_interval = std::chrono::hours(1);  // the writer sleeps until close(): it has fallen behind
  LatencyLogWriter w(file, opts);
  int accepted = 0;
  for (int i = 0; i < 40; ++i) {
    LatencyRecord r;
    r.frame_id = i;
    accepted += w.submit(r) ? 1 : 0;
  }
  EXPECT_EQ(accepted, 16);
  EXPECT_EQ(w.lost(), 24u);
  const auto stats = w.close();
  EXPECT_EQ(stats.written, 16u);
  EXPECT_EQ(stats.lost, 24u);
  const auto lines = lines_of(slurp(file));
  EXPECT_EQ(lines.back(), "# end records=16 lost=24");
  EXPECT_EQ(lines[4].rfind("0,", 0), 0u) << "the oldest records are kept, the newest dropped";
}

// Producers on several threads while the writer drains: every record is either written or counted lost.
TEST(LatencyLog, ConcurrentProducersAreWrittenOrCounted) {
  test::TempDir dir;
  const fs::path file = dir.path() / "latency.csv";
  LatencyLogOptions opts;
  opts.ring_capacity = 64;
  opts.drain_interval = std::chrono::milliseconds(1);
  LatencyLogWriter w(file, opts);
  constexpr int kThreads = 3;
  constexpr int kPerThread = 5000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&w, t] {
      for (int i = 0; i < kPerThread; ++i) {
        LatencyRecord r;
        r.frame_id = t * kPerThread + i;
        r.arrival_ns = i;
        w.submit(r);
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  const auto stats = w.close();
  EXPECT_EQ(stats.written + stats.lost, static_cast<uint64_t>(kThreads * kPerThread));
  const auto lines = lines_of(slurp(file));
  // magic, run_mode, camera_clock, columns, rows..., end
  EXPECT_EQ(lines.size(), 5u + stats.written);
}

TEST(LatencyLog, MissingFolderIsAClearError) {
  test::TempDir dir;
  const fs::path file = dir.path() / "no" / "such" / "latency.csv";
  try {
    LatencyLogWriter w(file);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace headtrack::engine
