#include "support/test_support.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>

namespace headtrack::test {

uint64_t seed() {
  static const uint64_t value = [] {
    uint64_t s = 0;
    if (const char* env = std::getenv("HEADTRACK_TEST_SEED"); env != nullptr && *env != '\0') {
      s = std::strtoull(env, nullptr, 10);
    } else {
      s = std::random_device{}();
    }
    std::fprintf(stderr, "seed: %llu (set HEADTRACK_TEST_SEED=%llu to repeat)\n",
                 static_cast<unsigned long long>(s), static_cast<unsigned long long>(s));
    return s;
  }();
  return value;
}

namespace {

// When every test of a program skipped (and none failed), says so on a line of its own, which CTest's
// SKIP_REGULAR_EXPRESSION (tests/CMakeLists.txt) turns into "Skipped" rather than "Passed".
class EverySkippedListener : public ::testing::EmptyTestEventListener {
  void OnTestProgramEnd(const ::testing::UnitTest& u) override {
    if (u.test_to_run_count() > 0 && u.failed_test_count() == 0 &&
        u.skipped_test_count() == u.test_to_run_count())
      std::printf("\nheadtrack-tests: every test of this program skipped\n");
  }
};

const bool kListenerAdded = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new EverySkippedListener);
  return true;
}();

}  // namespace

bool require_everything() {
  (void)kListenerAdded;
  const char* env = std::getenv("HEADTRACK_REQUIRE_DATA");
  return env != nullptr && std::string(env) == "1";
}

std::optional<std::filesystem::path> data_dir() {
  if (const char* env = std::getenv("HEADTRACK_DATA"); env != nullptr && *env != '\0') {
    if (std::filesystem::is_directory(env)) return std::filesystem::path(env);
    return std::nullopt;
  }
  const std::filesystem::path p(HEADTRACK_TEST_DATA_DEFAULT);
  if (std::filesystem::is_directory(p)) return std::filesystem::canonical(p);
  return std::nullopt;
}

std::string data_dir_hint() {
  const char* env = std::getenv("HEADTRACK_DATA");
  return std::string("third-party data not found (looked in ") +
         (env != nullptr && *env != '\0' ? std::string("HEADTRACK_DATA=") + env
                                         : std::string(HEADTRACK_TEST_DATA_DEFAULT)) +
         "); set HEADTRACK_DATA to the shared data folder";
}

std::filesystem::path headtrack_binary() {
  if (const char* env = std::getenv("HEADTRACK_BINARY"); env != nullptr && *env != '\0') {
    if (!std::filesystem::is_regular_file(env)) {
      throw std::runtime_error(std::string("HEADTRACK_BINARY=") + env + ": no such program");
    }
    return std::filesystem::path(env);
  }
  return std::filesystem::path(HEADTRACK_BINARY_DIR) / "apps" / "headtrack" / "headtrack";
}

TempDir::TempDir() {
  const auto base = std::filesystem::temp_directory_path();
  std::mt19937_64 rng(std::random_device{}());
  for (int i = 0; i < 100; ++i) {
    auto p =
        base / ("headtrack-test-" + std::to_string(::getpid()) + "-" + std::to_string(rng() % 1000000000));
    if (std::filesystem::create_directory(p)) {
      path_ = p;
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary folder in " + base.string());
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace headtrack::test
