#include "progress.hpp"

#include "interrupt.hpp"

#include <unistd.h>

#include <cstdio>

namespace headtrack::app {

TerminalProgress::TerminalProgress(bool interruptible)
    : on_(::isatty(STDERR_FILENO) != 0), interruptible_(interruptible) {}

TerminalProgress::~TerminalProgress() {
  if (on_ && drawn_) std::fputs("\n", stderr);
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
}

}  // namespace headtrack::app
