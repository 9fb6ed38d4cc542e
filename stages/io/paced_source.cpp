#include "io/paced_source.hpp"

#include <time.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace headtrack::io {
namespace {

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Sleeps the calling thread until `t_ns` on the steady clock (CLOCK_MONOTONIC on Linux, as libstdc++'s
// steady_clock), through a signal that interrupts the sleep. No <thread> in stages/: only the caller's
// thread waits.
void sleep_until_steady(int64_t t_ns) {
  timespec until{};
  until.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  until.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr) == EINTR) {
  }
}

}  // namespace

PacedSource::PacedSource(std::unique_ptr<FrameSource> inner, PaceOptions options)
    : inner_(std::move(inner)), o_(std::move(options)) {
  if (!(o_.speed > 0) || !std::isfinite(o_.speed))
    throw std::invalid_argument("pace: the speed must be a positive number");
  if (!o_.now_ns) o_.now_ns = steady_ns;
  if (!o_.sleep_until_ns) o_.sleep_until_ns = sleep_until_steady;
}

bool PacedSource::read(cv::Mat& left, cv::Mat& right, FrameInfo& info) {
  if (!inner_->read(left, right, info)) return false;
  const int64_t ts = info.left_timestamp_ns;
  if (stats_.frames == 0) {
    start_ns_ = o_.now_ns();
    first_ts_ = last_ts_ = ts;
    ++stats_.frames;
    return true;
  }
  // Timestamps that stand still or go back (a source without real ones) fall back to the frame rate,
  // for the rest of the run.
  if (ts <= last_ts_ && inner_->fps() > 0) by_fps_ = true;
  last_ts_ = ts;
  const double since_first_s = by_fps_ ? static_cast<double>(stats_.frames) / inner_->fps()
                                       : static_cast<double>(ts - first_ts_) * 1e-9;
  const int64_t due = start_ns_ + static_cast<int64_t>(std::llround(since_first_s / o_.speed * 1e9));
  const int64_t now = o_.now_ns();
  if (now < due) {
    o_.sleep_until_ns(due);
    stats_.slept_ns += due - now;
  } else if (now - due > o_.late_after_ns) {
    ++stats_.late;
    stats_.max_late_ns = std::max(stats_.max_late_ns, now - due);
  }
  ++stats_.frames;
  return true;
}

}  // namespace headtrack::io
