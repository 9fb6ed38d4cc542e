#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "profiling/latency_log.hpp"
#include "support/test_support.hpp"
#include "synthetic_log.hpp"

namespace headtrack::profiling {
namespace {

namespace e = headtrack::engine;
namespace fs = std::filesystem;

void expect_same(const e::LatencyRecord& a, const e::LatencyRecord& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.camera_ns, b.camera_ns);
  EXPECT_EQ(a.arrival_ns, b.arrival_ns);
  EXPECT_EQ(a.start_ns, b.start_ns);
  EXPECT_EQ(a.end_ns, b.end_ns);
  EXPECT_EQ(a.output_ns, b.output_ns);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.drop, b.drop);
}

TEST(LatencyLogReader, ReadsWhatTheWriterWrote) {
  test::TempDir dir;
  const auto file = dir.path() / "latency.csv";
  const auto records = test::synthetic_records(50);
  test::write_log(file, records);
  const LatencyLog log = read_latency_log(file);
  EXPECT_EQ(log.name, file.string());
  EXPECT_EQ(log.run_mode, e::RunMode::live);
  EXPECT_TRUE(log.camera_clock_is_host);
  EXPECT_EQ(log.source, "synthetic test log");
  EXPECT_EQ(log.lost, 0u);
  ASSERT_EQ(log.records.size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    expect_same(log.records[i], records[i]);
  }
}

std::string valid_text() {
  return std::string(e::kLatencyLogMagic) + "\n# run_mode=replay\n# camera_clock=camera\n" +
         e::latency_log_columns() + "\n";
}

std::string row(int64_t id) {
  std::string s = std::to_string(id) + ",1,2";
  for (std::size_t i = 0; i < 2 * e::kStageCount; ++i) {
    s += ",";
  }
  return s + ",3,track,";
}

void expect_error(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  try {
    parse_latency_log(in, "LOG.csv");
    ADD_FAILURE() << "accepted; expected an error about " << what;
  } catch (const LatencyLogError& err) {
    const std::string msg = err.what();
    EXPECT_EQ(msg.rfind("LOG.csv", 0), 0u) << "the message starts with the file: " << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(LatencyLogReader, MinimalLogParses) {
  std::istringstream in(valid_text() + row(0) + "\n" + row(1) + "\n# end records=2 lost=5\n");
  const auto log = parse_latency_log(in, "LOG.csv");
  ASSERT_EQ(log.records.size(), 2u);
  EXPECT_EQ(log.lost, 5u);
  EXPECT_FALSE(log.camera_clock_is_host);
  EXPECT_EQ(log.records[1].frame_id, 1);
  EXPECT_EQ(log.records[1].output_ns, 3);
  EXPECT_EQ(log.records[1].start_ns[0], e::kNoTime);
}

TEST(LatencyLogReader, CorruptLogsAreClearErrors) {
  const std::string end = "# end records=1 lost=0\n";
  expect_error("", "empty file");
  expect_error("hello,world\n1,2\n", "not a headtrack latency log");
  expect_error("# headtrack latency log v9\n", "unsupported version");
  expect_error(std::string(e::kLatencyLogMagic) + "\n", "ends before the column row");
  expect_error(std::string(e::kLatencyLogMagic) + "\nframe_id,bogus_ns,mode,drop\n" + end,
               "unknown column 'bogus_ns'");
  expect_error(std::string(e::kLatencyLogMagic) + "\ncamera_ns,mode,drop\n" + end, "no 'frame_id' column");
  expect_error(valid_text() + row(0), "incomplete");
  expect_error(valid_text() + row(0) + "\n", "no '# end' line");
  expect_error(valid_text() + "1,2,3\n" + end, ":5: 3 fields");
  expect_error(valid_text() + "x" + row(0) + "\n" + end, "is not an integer");
  std::string bad_mode = row(0);
  bad_mode.replace(bad_mode.find("track"), 5, "flying");
  expect_error(valid_text() + bad_mode + "\n" + end, "mode 'flying'");
  expect_error(valid_text() + row(0) + "\n# end records=3 lost=0\n", "says 3 records, the file holds 1");
  expect_error(valid_text() + row(0) + "\n# end records=x\n", "malformed end line");
  expect_error(valid_text() + row(0) + "\n" + end + row(1) + "\n", "text after the '# end' line");
  expect_error(std::string(e::kLatencyLogMagic) + "\n# run_mode=fast\n", "run_mode 'fast'");
}

TEST(LatencyLogReader, MissingFileOrFolder) {
  test::TempDir dir;
  try {
    read_latency_log(dir.path() / "nope.csv");
    FAIL();
  } catch (const LatencyLogError& err) {
    EXPECT_NE(std::string(err.what()).find("nope.csv: no such file"), std::string::npos) << err.what();
  }
  EXPECT_THROW(read_latency_log(dir.path()), LatencyLogError);
}

}  // namespace
}  // namespace headtrack::profiling
