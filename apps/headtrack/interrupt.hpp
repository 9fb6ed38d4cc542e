// Ctrl-C (SIGINT) and SIGTERM end every command cleanly. main() installs the handler before anything
// else, so a signal at any moment is seen: it records the signal and calls the hook of the InterruptGuard
// that lives at that moment (async-signal-safe, e.g. an atomic store that stops a live camera); a second
// signal kills at once (SA_RESETHAND). Long loops see it through throw_if_interrupted() (TerminalProgress
// calls it on every update): an Interrupted exception unwinds them, every staging folder and temporary
// file is removed on the way, and main() prints what was not written and exits 128 + the signal's number
// (130 for SIGINT, 143 for SIGTERM). Commands that end on a signal with what they have (track, a live
// record, fake-cameras) check interrupted() instead, finish their outputs and report, and main() then
// exits with the same status. SIGPIPE is ignored: a closed pipe is a write error, not a silent death.
#pragma once

#include <atomic>
#include <csignal>
#include <stdexcept>
#include <string>

namespace headtrack::app {

namespace interrupt_detail {
inline volatile std::sig_atomic_t signal_number = 0;
inline std::atomic<void (*)()> hook{nullptr};
}  // namespace interrupt_detail

extern "C" inline void headtrack_on_interrupt(int sig) {
  if (interrupt_detail::signal_number == 0) interrupt_detail::signal_number = sig;
  if (auto* f = interrupt_detail::hook.load()) f();
}

// Once, first thing in main().
void install_interrupt_handlers();

inline bool interrupted() {
  return interrupt_detail::signal_number != 0;
}
// 128 + the signal's number once one came, else 0.
inline int interrupted_exit_status() {
  return interrupted() ? 128 + static_cast<int>(interrupt_detail::signal_number) : 0;
}
// "SIGINT" or "SIGTERM".
const char* interrupt_name();

// Thrown by throw_if_interrupted; main() prints "headtrack: interrupted by SIGINT: WHAT" and exits 130/143.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
void throw_if_interrupted();

// While it lives, a signal also calls `hook` (async-signal-safe).
class InterruptGuard {
 public:
  explicit InterruptGuard(void (*hook)() = nullptr) {
    interrupt_detail::hook.store(hook);
    if (hook != nullptr && interrupted()) hook();  // a signal before the guard: act on it now
  }
  ~InterruptGuard() { interrupt_detail::hook.store(nullptr); }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  static bool interrupted() { return app::interrupted(); }
};

}  // namespace headtrack::app
