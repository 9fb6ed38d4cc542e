#include "view_page.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "cli.hpp"
#include "interrupt.hpp"

namespace headtrack::app {

CLI::Option* add_view_option(CLI::App* cmd, std::string& view) {
  return cmd
      ->add_option("--view", view,
                   "Serve a live page of what the tracker sees on [HOST:]PORT (alone: 127.0.0.1:8080, this "
                   "machine only; 0.0.0.0:PORT opens it to the network)")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8080");
}

engine::view::Address view_address(const std::string& value) {
  try {
    return engine::view::parse_address(value);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--view ") + e.what());  // a malformed flag: exit 2
  }
}

void serve_until_interrupted(const std::string& what, const std::string& url) {
  fmt::print("view: {} at {} (Ctrl-C ends)\n", what, url);
  std::fflush(stdout);
  InterruptGuard guard;
  while (!InterruptGuard::interrupted()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
}

}  // namespace headtrack::app
