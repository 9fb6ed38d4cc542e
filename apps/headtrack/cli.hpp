// What every subcommand shares: how it registers, how it fails, how it writes files.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace headtrack::app {

// A user-facing failure: the message names the file or flag and what is wrong. main() prints it as
// "headtrack: error: MESSAGE" and exits with status 1.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every subcommand lives in its own file cmd_NAME.cpp and registers itself at start-up:
//   const CommandRegistration kRegistration{70, add_track_command};
// `order` sets its place in --help: demo 10, simulate 20, calibrate 30, record 40, train 50,
// background 60, track 70, eval 75, fake-cameras 80, latency-report 90, cpu 100, bench-kernels 110.
using AddCommandFn = void (*)(CLI::App& app);
struct CommandRegistration {
  CommandRegistration(int order, AddCommandFn add);
};
// Adds every registered subcommand to the app, by order. Every floating-point option of every command
// then takes only finite numbers ("nan", "inf" are refused with the flag's name; a range check alone
// lets NaN through).
void add_registered_commands(CLI::App& app);

// The text main() prints after "headtrack: error: ": the exception's message, or for an OpenCV
// exception that reached the top its reason without the source path of OpenCV's build.
std::string user_message(const std::exception& e);

}  // namespace headtrack::app
