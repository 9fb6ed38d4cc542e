// What every subcommand shares: how it registers, how it fails, how it writes files.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace headtrack::app {

// A user-facing failure: the message names the file or flag and what is wrong. main() prints it as
// "headtrack: error: MESSAGE" and exits with status 1 (a run-time error: a file, a camera, the data).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A command line that cannot be run as given (a flag's value or a combination of flags CLI11 cannot
// check by itself): printed like Error, but the exit status is 2, as for a missing or unknown flag.
class UsageError : public Error {
 public:
  using Error::Error;
};

// Exit statuses (README, "Exit status").
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntimeError = 1;
inline constexpr int kExitUsageError = 2;

// Validators whose messages read well ("--frames: -3 is not a whole number of at least 1"), instead of
// CLI::PositiveNumber's range up to 1.8e308.
CLI::Validator at_least(double lo);
CLI::Validator whole_at_least(long long lo);

// --frame-format png|pgm of the commands that write recordings (record, simulate): how left/ and right/
// are stored (io/recording.hpp); `format` keeps its value (the default) unless given.
void add_frame_format_option(CLI::App& cmd, std::string& format);

// Every subcommand lives in its own file cmd_NAME.cpp and registers itself at start-up:
//   const CommandRegistration kRegistration{70, add_track_command};
// `order` sets its place in --help: demo 10, simulate 20, calibrate 30, record 40, train 50,
// background 60, track 70, config 72, eval 75, fake-cameras 80, latency-report 90, cpu 100,
// bench-kernels 110.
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
