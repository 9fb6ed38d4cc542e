// A one-line progress display on stderr, shown only when stderr is a terminal and the log level is not
// --quiet, redrawn at most ten times a second; the line is ended when the display is destroyed. Shared
// by every long subcommand. Log messages (log.hpp) clear a drawn line before they are printed.
#pragma once

#include <chrono>
#include <string>

namespace headtrack::app {

class TerminalProgress {
 public:
  TerminalProgress();
  ~TerminalProgress();
  TerminalProgress(const TerminalProgress&) = delete;
  TerminalProgress& operator=(const TerminalProgress&) = delete;

  // Redraws the line (always when `last`, otherwise at most every 100 ms).
  void show(const std::string& line, bool last = false);
  bool on() const { return on_; }

 private:
  bool on_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace headtrack::app
