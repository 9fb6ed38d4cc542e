// What the live capture tests share: a network namespace this process joins, fake-camera processes
// in it, and a small recording whose frames say which frame they are.
#pragma once

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "io/recording.hpp"
#include "support/test_support.hpp"

extern char** environ;

namespace headtrack::capture::test {

namespace fs = std::filesystem;

inline fs::path netns_script() {
  return fs::path(HEADTRACK_SOURCE_DIR) / "scripts" / "netns";
}

// A network namespace with lo up and 127.0.0.2/8 on it (scripts/netns), which this process's
// main thread joins, so the sockets Aravis opens (from this thread) and the processes it starts live
// there. The destructor goes back to the original namespace and deletes it.
class Netns {
 public:
  Netns() {
    name_ = "htcap-" + std::to_string(::getpid());
    remove_stale();
    const auto r = headtrack::test::run_command(netns_script().string() + " create " + name_);
    if (r.status != 0) {
      error_ = "cannot create a network namespace (needs root and `ip netns add`): " + r.output;
      return;
    }
    created_ = true;
    original_ = ::open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
    const int fd = ::open(("/run/netns/" + name_).c_str(), O_RDONLY | O_CLOEXEC);
    if (original_ < 0 || fd < 0 || ::setns(fd, CLONE_NEWNET) != 0) {
      error_ = "cannot join network namespace " + name_;
    } else {
      joined_ = true;
    }
    if (fd >= 0) ::close(fd);
  }
  ~Netns() {
    if (joined_) (void)::setns(original_, CLONE_NEWNET);
    if (original_ >= 0) ::close(original_);
    if (created_) headtrack::test::run_command(netns_script().string() + " delete " + name_);
  }
  Netns(const Netns&) = delete;
  Netns& operator=(const Netns&) = delete;

  bool ok() const { return joined_; }
  const std::string& error() const { return error_; }
  const std::string& name() const { return name_; }

 private:
  // Namespaces left by a run of these tests that was killed before it could delete them.
  static void remove_stale() {
    const auto list = headtrack::test::run_command("ip netns list");
    std::istringstream in(list.output);
    std::string line;
    while (std::getline(in, line)) {
      const std::string n = line.substr(0, line.find(' '));
      if (n.rfind("htcap-", 0) != 0) continue;
      const int pid = std::atoi(n.c_str() + 6);
      if (pid > 0 && ::kill(pid, 0) != 0)
        headtrack::test::run_command(netns_script().string() + " delete " + n);
    }
  }

  std::string name_;
  std::string error_;
  bool created_ = false;
  bool joined_ = false;
  int original_ = -1;
};

// A child process (argv[0] a path), its stdout and stderr to `log`; killed by the destructor.
class Child {
 public:
  Child(std::vector<std::string> argv, fs::path log) : log_(std::move(log)) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() { stop(SIGKILL); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool started() const { return pid_ > 0; }
  // Sends `sig` and waits for the exit; returns the exit status (-1: killed by a signal or not running).
  int stop(int sig) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, sig);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  bool running() {
    if (pid_ <= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  std::string output() const {
    std::ifstream in(log_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // Waits until the output contains `text` (true), the process ends or `timeout` passes (false).
  bool wait_for(const std::string& text, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (output().find(text) != std::string::npos) return true;
      if (!running()) return output().find(text) != std::string::npos;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

 private:
  pid_t pid_ = -1;
  fs::path log_;
};

// Frame i of the test recording: every pixel depends on i and its position, so a frame (or any
// window of it) tells which frame it is and where it was cut from.
constexpr int kFrames = 12;
inline const cv::Size kSize{128, 96};

inline cv::Mat expected_frame(int side, int i) {
  cv::Mat m(kSize, CV_8UC1);
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x)
      m.at<uint8_t>(y, x) =
          static_cast<uint8_t>(side == 0 ? (i * 19 + x + 2 * y) & 255 : (i * 19 + 3 * x + y + 128) & 255);
  return m;
}

inline void write_test_recording(const fs::path& dir, double fps) {
  io::RecordingWriter w(dir, kSize, fps, "capture test pattern");
  for (int i = 0; i < kFrames; ++i) {
    io::FrameInfo info;
    info.frame_id = i;
    info.left_timestamp_ns = info.right_timestamp_ns = static_cast<int64_t>(i * 1e9 / fps);
    w.write(expected_frame(0, i), expected_frame(1, i), info);
  }
  w.finish();
}

// A recording whose left and right frames are both the side-by-side frame left | right of the test
// pattern (for a camera that delivers stereo side by side).
inline void write_side_by_side_recording(const fs::path& dir, double fps) {
  io::RecordingWriter w(dir, cv::Size(2 * kSize.width, kSize.height), fps,
                        "capture test pattern, side by side");
  for (int i = 0; i < kFrames; ++i) {
    cv::Mat sbs;
    cv::hconcat(expected_frame(0, i), expected_frame(1, i), sbs);
    io::FrameInfo info;
    info.frame_id = i;
    info.left_timestamp_ns = info.right_timestamp_ns = static_cast<int64_t>(i * 1e9 / fps);
    w.write(sbs, sbs, info);
  }
  w.finish();
}

// The frame index whose `roi` window equals `frame`'s (and everything outside it is 0); -1 if none.
inline int which_frame(int side, const cv::Mat& frame, const cv::Rect& roi) {
  if (frame.size() != kSize || frame.type() != CV_8UC1) return -1;
  cv::Mat outside = frame.clone();
  outside(roi).setTo(0);
  if (cv::countNonZero(outside) != 0) return -1;
  for (int i = 0; i < kFrames; ++i)
    if (cv::norm(frame(roi), expected_frame(side, i)(roi), cv::NORM_INF) == 0) return i;
  return -1;
}

// Why `frame` (roi: the window it holds) is not frame `expected` of `side`, in words: how many rows
// of the window match it, are all 0, or match the same row of another frame (which ones).
inline std::string describe_mismatch(int side, const cv::Mat& frame, const cv::Rect& roi, int expected) {
  if (frame.size() != kSize || frame.type() != CV_8UC1 || expected < 0) return "not comparable";
  int same = 0, zero = 0, other = 0, none = 0;
  std::string others;
  for (int y = roi.y; y < roi.br().y; ++y) {
    const cv::Mat row = frame(cv::Rect(roi.x, y, roi.width, 1));
    if (cv::norm(row, expected_frame(side, expected)(cv::Rect(roi.x, y, roi.width, 1)), cv::NORM_INF) == 0) {
      ++same;
      continue;
    }
    if (cv::countNonZero(row) == 0) {
      ++zero;
      continue;
    }
    int match = -1;
    for (int s = 0; s < 2 && match < 0; ++s)
      for (int i = 0; i < kFrames && match < 0; ++i)
        if (cv::norm(row, expected_frame(s, i)(cv::Rect(roi.x, y, roi.width, 1)), cv::NORM_INF) == 0)
          match = s * 100 + i;
    if (match >= 0) {
      ++other;
      if (others.size() < 200) others += " row" + std::to_string(y) + "=" + std::to_string(match);
    } else {
      ++none;
    }
  }
  return "rows like frame " + std::to_string(expected) + ": " + std::to_string(same) +
         ", all 0: " + std::to_string(zero) +
         ", like another frame (side*100+index): " + std::to_string(other) + others +
         ", like none: " + std::to_string(none);
}

}  // namespace headtrack::capture::test
