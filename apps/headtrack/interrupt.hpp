// Ctrl-C and SIGTERM for commands that end cleanly on them (a live recording, live tracking, the fake
// cameras): while an InterruptGuard lives, either signal raises interrupted() and calls the guard's
// hook (which must be async-signal-safe, e.g. an atomic store); a second one kills at once.
#pragma once

#include <atomic>
#include <csignal>

namespace headtrack::app {

namespace interrupt_detail {
inline volatile std::sig_atomic_t interrupted = 0;
inline std::atomic<void (*)()> hook{nullptr};
}  // namespace interrupt_detail

extern "C" inline void headtrack_on_interrupt(int) {
  interrupt_detail::interrupted = 1;
  if (auto* f = interrupt_detail::hook.load()) f();
}

class InterruptGuard {
 public:
  explicit InterruptGuard(void (*hook)() = nullptr) {
    interrupt_detail::interrupted = 0;
    interrupt_detail::hook.store(hook);
    struct sigaction sa {};
    sa.sa_handler = headtrack_on_interrupt;
    sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C kills at once, should the first one not be enough
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
    interrupt_detail::hook.store(nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  static bool interrupted() { return interrupt_detail::interrupted != 0; }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace headtrack::app
