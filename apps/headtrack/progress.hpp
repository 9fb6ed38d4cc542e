// A one-line progress display on stderr, shown only when stderr is a terminal and the log level is not
// --quiet, redrawn at most ten times a second; the line is ended when the display is destroyed. Shared
// by every long subcommand, and where their loops see Ctrl-C. Log messages (log.hpp) clear a drawn line
// before they are printed.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace headtrack::app {

class TerminalProgress {
 public:
  // interruptible: show() throws Interrupted once SIGINT or SIGTERM came (interrupt.hpp); commands that
  // end on a signal with what they have (track) pass false and stop by their own check.
  explicit TerminalProgress(bool interruptible = true);
  ~TerminalProgress();
  TerminalProgress(const TerminalProgress&) = delete;
  TerminalProgress& operator=(const TerminalProgress&) = delete;

  // Redraws the line (always when `last`, otherwise at most every 100 ms).
  void show(const std::string& line, bool last = false);
  bool on() const { return on_; }

 private:
  bool on_;
  bool interruptible_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

// The progress line of a tracking run: "frame 120/300 (track)" when the length is known, else (live
// cameras) "frame 5230, 26.1 s, 200 fps (track)".
std::string tracking_progress(int64_t frames, int64_t total, double seconds, const char* mode);

double seconds_since(std::chrono::steady_clock::time_point t);

}  // namespace headtrack::app
