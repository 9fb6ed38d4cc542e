// The command line's contract (README, "Exit status"): 0 success, 1 a run-time error, 2 a usage error,
// every error one line starting "headtrack: error: "; the log levels of --quiet and --verbose.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "support/test_support.hpp"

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

}  // namespace
}  // namespace headtrack
