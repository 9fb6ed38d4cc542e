#include "interrupt.hpp"

namespace headtrack::app {

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = headtrack_on_interrupt;
  sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C kills at once, should the first one not be enough
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

const char* interrupt_name() {
  switch (interrupt_detail::signal_number) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

void throw_if_interrupted() {
  if (interrupted()) throw Interrupted(std::string("interrupted by ") + interrupt_name());
}

}  // namespace headtrack::app
