// Helpers every test suite shares: the seed, the third-party data folder, the headtrack binary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace headtrack::test {

// The seed of this test run: HEADTRACK_TEST_SEED if set, otherwise a fresh one. Printed once at start
// ("seed: N, set HEADTRACK_TEST_SEED=N to repeat") so any failure can be run again.
uint64_t seed();

// ../shared/data beside the checkout, or HEADTRACK_DATA; empty if neither exists. Tests that need it
// call GTEST_SKIP() with a message naming the folder they looked for.
std::optional<std::filesystem::path> data_dir();
std::string data_dir_hint();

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
