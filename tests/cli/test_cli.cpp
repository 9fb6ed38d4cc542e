// The command line's contract (README, "Exit status"): 0 success, 1 a run-time error, 2 a usage error,
// every error one line starting "headtrack: error: "; the log levels of --quiet and --verbose.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "support/test_support.hpp"
#include "track/tracker.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

std::string H() {
  return "'" + test::headtrack_binary().string() + "'";
}

struct Case {
  std::string args;
  int status;
  std::string says;  // a part of the error line
};

void expect(const Case& c) {
  const auto r = test::run_command(H() + " " + c.args);
  EXPECT_EQ(r.status, c.status) << "headtrack " << c.args << "\n" << r.output;
  if (c.status != 0) {
    EXPECT_EQ(r.output.rfind("headtrack: error: ", 0), 0u) << "headtrack " << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos)
        << "headtrack " << c.args << " should say '" << c.says << "'\n"
        << r.output;
  }
}

TEST(ExitStatus, UsageErrorsExitTwo) {
  for (const Case& c : std::initializer_list<Case>{
           {"", 2, "a command is required"},
           {"nosuch", 2, "unknown command 'nosuch'"},
           {"--nosuch track", 2, "unknown option '--nosuch'"},
           {"track", 2, "track: --input is required"},
           // The unknown flag is named, not the required one it displaced.
           {"track --inptu x --user u --profiles p", 2, "unknown option '--inptu'"},
           {"track --input x --user u --profiles p --frames -3", 2, "--frames: -3 is below 1"},
           {"track --input x --user u --profiles p --frames 2.5", 2, "'2.5' is not a whole number"},
           {"track --input x --user u --profiles p --camera-clock moon", 2, "--camera-clock"},
           {"track --input x --user u --profiles p --serial --threads 2", 2, "--threads"},
           // Flags that do not go together, found by the command itself.
           {"track --input x --user u --profiles p --roi-fps 100", 2, "--roi-fps needs --roi-margin"},
           {"calibrate", 2, "calibrate: a command is required"},
           {"calibrate stereo --pairs p --square 0 --out c.yml --board 9y6", 2, "--board 9y6"},
           {"--cpu sse5 cpu", 2, "--cpu"},
       })
    expect(c);
}

TEST(ExitStatus, RunTimeErrorsExitOne) {
  test::TempDir tmp;
  for (const Case& c : std::initializer_list<Case>{
           {"track --input " + (tmp.path() / "none").string() + " --user u --profiles p", 1,
            "does not exist"},
           {"latency-report " + (tmp.path() / "none.csv").string() + " --out " + (tmp.path() / "r").string(),
            1, "none.csv"},
       })
    expect(c);
}

TEST(ExitStatus, HelpAndVersionExitZero) {
  for (const std::string args : {"--help", "track --help", "calibrate stereo --help", "--version"}) {
    const auto r = test::run_command(H() + " " + args);
    EXPECT_EQ(r.status, 0) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("headtrack: error"), std::string::npos) << args << "\n" << r.output;
  }
  const auto help = test::run_command(H() + " --help");
  EXPECT_NE(help.output.find("Exit status: 0 success, 1 a run-time error"), std::string::npos) << help.output;
}

TEST(ExitStatus, TheEnvironmentIsCheckedToo) {
  const auto r = test::run_command("HEADTRACK_CPU=sse5 " + H() + " cpu");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output.rfind("headtrack: error: ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find("HEADTRACK_CPU"), std::string::npos) << r.output;
}

// ---- the tracker config (track --config) -----------------------------------------------------------

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void expect_same(const track::TrackerConfig& a, const track::TrackerConfig& b) {
  for (const auto& f : track::tracker_config_fields()) EXPECT_EQ(f.value(a), f.value(b)) << f.name;
}

TEST(TrackerConfig, TheDefaultsFileReadsBackAsTheDefaults) {
  test::TempDir tmp;
  const auto r = test::run_command(H() + " config defaults --out " + (tmp.path() / "t.yml").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = read_text(tmp.path() / "t.yml");
  EXPECT_NE(text.rfind("%YAML", 0), 0u) << "plain YAML, as a person writes it";
  for (const auto& f : track::tracker_config_fields()) {
    EXPECT_NE(text.find(std::string("\n") + f.name + ": "), std::string::npos) << f.name;
  }
  expect_same(track::load_tracker_config(tmp.path() / "t.yml"), track::TrackerConfig{});
  // Printing is the same text.
  EXPECT_EQ(test::run_command(H() + " config defaults 2>/dev/null").output, text);
  // A second --out without --force leaves the file as it was.
  std::ofstream(tmp.path() / "t.yml") << "smoothing_window: 2\n";
  const auto again = test::run_command(H() + " config defaults --out " + (tmp.path() / "t.yml").string());
  EXPECT_EQ(again.status, 1) << again.output;
  EXPECT_EQ(read_text(tmp.path() / "t.yml"), "smoothing_window: 2\n");
}

TEST(TrackerConfig, PlainYamlWithOrWithoutOpenCvsHeader) {
  test::TempDir tmp;
  const std::string body = "recognition_threshold: 7.5\nbackground_test: false\nsmoothing_window: 2\n";
  for (const std::string head :
       {"", "%YAML:1.0\n", "%YAML:1.0\n---\n", "---\n", "\xEF\xBB\xBF", "\n# a comment\n"}) {
    std::ofstream(tmp.path() / "c.yml", std::ios::binary) << head << body;
    const auto c = track::load_tracker_config(tmp.path() / "c.yml");
    EXPECT_EQ(c.recognition_threshold, 7.5) << "header '" << head << "'";
    EXPECT_FALSE(c.background_test) << "header '" << head << "'";
    EXPECT_EQ(c.smoothing_window, 2) << "header '" << head << "'";
    EXPECT_EQ(c.detection_threshold, track::TrackerConfig{}.detection_threshold)
        << "a missing field keeps its default";
  }
  // `config show` prints what a file gives; a bad file is a run-time error naming it and the field.
  std::ofstream(tmp.path() / "c.yml") << body;
  const auto show = test::run_command(H() + " config show " + (tmp.path() / "c.yml").string());
  ASSERT_EQ(show.status, 0) << show.output;
  EXPECT_NE(show.output.find("\nrecognition_threshold: 7.5\n"), std::string::npos) << show.output;
  EXPECT_NE(show.output.find("\nbackground_test: false\n"), std::string::npos) << show.output;
  std::ofstream(tmp.path() / "bad.yml") << "smoothing_window: 99\n";
  const auto bad = test::run_command(H() + " config show " + (tmp.path() / "bad.yml").string());
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("bad.yml"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("smoothing_window"), std::string::npos) << bad.output;
}

// README.md's table ("Tracker config") lists every field with its default and range, as the program has
// them: the documentation cannot fall behind the code.
TEST(TrackerConfig, TheReadmeDocumentsEveryField) {
  const std::string readme = read_text(fs::path(HEADTRACK_SOURCE_DIR) / "README.md");
  ASSERT_FALSE(readme.empty());
  const track::TrackerConfig defaults;
  for (const auto& f : track::tracker_config_fields()) {
    const std::regex row("\\| `" + std::string(f.name) + "` \\| ([^|]+) \\| ([^|]+) \\| [^|\\n]+\\|");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(readme, m, row)) << "README.md has no table row for " << f.name;
    const double v = f.value(defaults);
    const std::string want_default = f.kind == track::TrackerConfigField::Kind::boolean
                                         ? (v != 0 ? "true" : "false")
                                         : (std::ostringstream() << v).str();
    EXPECT_EQ(m[1].str(), want_default) << f.name;
    const std::string range = f.kind == track::TrackerConfigField::Kind::boolean
                                  ? "true, false"
                                  : (std::ostringstream() << f.lo << " .. " << f.hi).str();
    EXPECT_EQ(m[2].str().rfind(range, 0), 0u) << f.name << ": '" << m[2].str() << "', want '" << range << "'";
  }
}

}  // namespace
}  // namespace headtrack
