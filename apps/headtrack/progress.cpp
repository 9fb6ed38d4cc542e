#include "progress.hpp"

#include "interrupt.hpp"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

#include "log.hpp"

namespace headtrack::app {

TerminalProgress::TerminalProgress(bool interruptible)
    : on_(::isatty(STDERR_FILENO) != 0 && log::level() != log::Level::quiet), interruptible_(interruptible) {}

TerminalProgress::~TerminalProgress() {
  if (on_ && drawn_) {
    std::fputs("\n", stderr);
    log::set_progress_drawn(false);
  }
}

void TerminalProgress::show(const std::string& line, bool last) {
  // Every long loop shows its progress: a Ctrl-C is seen here (interrupt.hpp), terminal or not.
  if (interruptible_) throw_if_interrupted();
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!last && drawn_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
  std::fflush(stderr);
  log::set_progress_drawn(!line.empty());
}

std::string tracking_progress(int64_t frames, int64_t total, double seconds, const char* mode) {
  if (total >= 0) return fmt::format("tracking: frame {}/{} ({})", frames, total, mode);
  return fmt::format("tracking: frame {}, {:.1f} s, {:.0f} fps ({})", frames, seconds,
                     seconds > 0 ? static_cast<double>(frames) / seconds : 0.0, mode);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace headtrack::app
