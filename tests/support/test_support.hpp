// Helpers every test suite shares: the seed, the third-party data folder, the headtrack binary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace headtrack::test {

// The seed of this test run: HEADTRACK_TEST_SEED if set, otherwise a fresh one. Printed once at start
// ("seed: N, set HEADTRACK_TEST_SEED=N to repeat") so any failure can be run again.
uint64_t seed();

// ../shared/data beside the checkout, or HEADTRACK_DATA; empty if neither exists. Tests that need it
// end with HEADTRACK_MISSING() << data_dir_hint().
std::optional<std::filesystem::path> data_dir();
std::string data_dir_hint();

// HEADTRACK_REQUIRE_DATA=1 (CI sets it): a test that would skip because something it needs is missing
// here (the shared data folder, a package's file, a network namespace, root's privileges, a CPU level
// that HEADTRACK_CPU asks for) fails instead, so that CI cannot pass on tests that never ran.
bool require_everything();

// The headtrack program of this build, or the one HEADTRACK_BINARY names (a sanitizer build's tests
// that only need the CLI to make data run another build's, which that build then need not compile).
std::filesystem::path headtrack_binary();

// A fresh empty folder under the build's temporary area, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command; returns its exit status and what it printed (stdout and stderr together).
struct CommandResult {
  int status = -1;
  std::string output;
};
CommandResult run_command(const std::string& command);

}  // namespace headtrack::test

// Ends the test because something it needs is missing: skipped, or failed under HEADTRACK_REQUIRE_DATA=1.
// Streams its reason like GTEST_SKIP(): `if (!data) HEADTRACK_MISSING() << test::data_dir_hint();`
#define HEADTRACK_MISSING()                                                                                \
  return GTEST_MESSAGE_("missing (HEADTRACK_REQUIRE_DATA=1 makes this a failure): ",                       \
                        ::headtrack::test::require_everything() ? ::testing::TestPartResult::kFatalFailure \
                                                                : ::testing::TestPartResult::kSkip)
