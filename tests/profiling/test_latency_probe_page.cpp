// The latency probe's page in a real browser (Debian's chromium, headless): the page picks up each flip
// the probe makes and reports having drawn it (POST /api/probe/shown), flip after flip. Skips with a
// message where chromium is missing. A few seconds.
//
// Not checked here: a screenshot of the square's colour. Chromium's headless --screenshot is taken at
// the page's load, or with --virtual-time-budget once the network is idle, which the page's long poll
// never is.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "engine/core/latency_record.hpp"
#include "engine/view/probe_square.hpp"
#include "support/test_support.hpp"

extern char** environ;

namespace headtrack {
namespace {

std::optional<std::string> chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (::access(c, X_OK) == 0) return std::string(c);
  return std::nullopt;
}

TEST(ProbePage, TheBrowserTakesEachFlipAndReportsDrawingIt) {
  const auto chrome = chromium();
  if (!chrome)
    GTEST_SKIP() << "chromium is not installed (Debian: apt-get install chromium): no browser test";
  test::TempDir tmp;
  engine::view::ProbeSquare square({"127.0.0.1", 0});
  // A headless browser that stays on the page (the remote debugging port keeps it running) until killed.
  std::vector<std::string> argv = {*chrome,
                                   "--headless",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--window-size=640,400",
                                   "--remote-debugging-port=0",
                                   "--user-data-dir=" + (tmp.path() / "profile").string(),
                                   square.url()};
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, (tmp.path() / "chromium.log").c_str(), O_WRONLY | O_CREAT,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);

  EXPECT_TRUE(square.wait_for_page(std::chrono::seconds(120))) << "the browser never asked for the square";
  for (int64_t flip = 1; flip <= 4 && !::testing::Test::HasFailure(); ++flip) {
    const int64_t before = engine::steady_now_ns();
    square.show(flip, flip % 2 == 1);
    std::optional<int64_t> shown;
    for (int i = 0; i < 6000 && !shown; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      shown = square.shown_ns(flip);
    }
    ASSERT_TRUE(shown) << "flip " << flip << ": the page did not report drawing it in 60 s";
    EXPECT_GE(*shown, before);
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

}  // namespace
}  // namespace headtrack
