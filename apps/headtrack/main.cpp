// headtrack: one program, one subcommand per job (DESIGN.md, "Interfaces that others rely on").
// Exit status: 0 success, 1 a run-time error (a file, a camera, the data), 2 a usage error (a missing,
// unknown or malformed flag, or flags that do not go together); every error is printed on stderr
// starting "headtrack: error: ". SIGINT/SIGTERM: 130/143 (interrupt.hpp).
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "cli.hpp"
#include "headtrack/kernels/cpu.hpp"
#include "interrupt.hpp"
#include "io/limits.hpp"
#include "log.hpp"

namespace {

namespace app = headtrack::app;

// The innermost subcommand given on the command line ("track", "calibrate stereo"), or "".
std::string command_path(const CLI::App& top) {
  std::string path;
  const CLI::App* at = &top;
  for (;;) {
    const auto subs = at->get_subcommands();
    if (subs.empty()) return path;
    at = subs.front();
    path += (path.empty() ? "" : " ") + at->get_name();
  }
}

int usage_error(const CLI::App& top, const std::string& message) {
  const std::string path = command_path(top);
  const std::string hint = path.empty() ? "headtrack --help lists the commands"
                                        : "headtrack " + path + " --help lists its options";
  std::fprintf(stderr, "headtrack: error: %s\n%s\n", message.c_str(), hint.c_str());
  return app::kExitUsageError;
}

// CLI11's own message, reworded where it would mislead: it checks required flags before it looks at
// words it could not place, so `track --inptu x` would say "--input is required"; the unknown word is
// the real mistake and is named first.
std::string parse_error_message(const CLI::App& top, const CLI::ParseError& e) {
  const std::string path = command_path(top);
  if (const auto extra = top.remaining(false); !extra.empty()) {
    const std::string& word = extra.front();
    return word.starts_with("-") ? fmt::format("unknown option '{}'", word)
                                 : fmt::format("unknown command '{}'", word);
  }
  if (const auto extra = top.remaining(true); !extra.empty()) {
    const std::string& word = extra.front();
    return word.starts_with("-") ? fmt::format("{}: unknown option '{}'", path, word)
                                 : fmt::format("{}: unexpected argument '{}'", path, word);
  }
  std::string m = e.what();
  if (m == "A subcommand is required") m = "a command is required";
  if (!path.empty() && !m.starts_with(path)) m = path + ": " + m;
  return m;
}

int run(int argc, char** argv) {
  namespace k = headtrack::kernels;
  CLI::App top{"headtrack: markerless stereo head tracker (two grayscale cameras, 3D head position over UDP)",
               "headtrack"};
  top.set_version_flag("--version", "headtrack " HEADTRACK_VERSION);
  top.require_subcommand(1);
  top.fallthrough();  // the global flags may also follow the subcommand
  top.footer(
      "Exit status: 0 success, 1 a run-time error (a file, a camera, the data), 2 a usage error (a missing,\n"
      "unknown or malformed flag).");
  std::string cpu;
  top.add_option("--cpu", cpu,
                 "Instruction set the kernels may use: scalar, sse2, avx2, avx512 or native "
                 "(default: native, or the environment variable HEADTRACK_CPU)")
      ->check(CLI::IsMember({"scalar", "sse2", "avx2", "avx512", "native"}))
      ->each([](const std::string& v) {
        const auto asked = *k::parse_level(v);
        if (k::select_level(asked) < asked)
          std::fprintf(stderr, "headtrack: warning: --cpu %s: this CPU has %s at most; the kernels use it\n",
                       v.c_str(), std::string(k::level_name(k::hardware_level())).c_str());
      });

  // Limits on what any input may make headtrack allocate (io/limits.hpp), raised only on request.
  // (Set as each is parsed, before the subcommand runs, as --cpu is.)
  int max_side = headtrack::io::input_limits().max_frame_side;
  int64_t max_pixels = headtrack::io::input_limits().max_frame_pixels;
  top.add_option("--max-frame-side", max_side,
                 "Largest frame width or height any input may have, in pixels (default 8192)")
      ->check(CLI::Range(16, 1 << 20))
      ->each([](const std::string& v) {
        auto l = headtrack::io::input_limits();
        l.max_frame_side = std::stoi(v);
        headtrack::io::set_input_limits(l);
      });
  top.add_option("--max-frame-pixels", max_pixels,
                 "Largest frame any input may have, in pixels (default 8388608 = 8 Mpx)")
      ->check(CLI::Range(int64_t{256}, int64_t{1} << 32))
      ->each([](const std::string& v) {
        auto l = headtrack::io::input_limits();
        l.max_frame_pixels = std::stoll(v);
        headtrack::io::set_input_limits(l);
      });
  auto* quiet = top.add_flag_callback(
      "-q,--quiet", [] { app::log::init(app::log::Level::quiet); },
      "Only warnings and errors on stderr (no progress line, no notes); results still go to stdout");
  top.add_flag_callback(
         "-v,--verbose", [] { app::log::init(app::log::Level::verbose); },
         "Also say what each command opened and chose (sources, calibration, profile, tracker config, "
         "kernels, graph, UDP)")
      ->excludes(quiet);

  app::add_registered_commands(top);

  try {
    const auto env = k::level_from_environment();
    if (!env.error.empty()) throw app::UsageError(env.error);
    if (!env.warning.empty()) std::fprintf(stderr, "headtrack: warning: %s\n", env.warning.c_str());
    top.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return top.exit(e);  // --help, --help-all, --version
    return usage_error(top, parse_error_message(top, e));
  } catch (const app::UsageError& e) {
    return usage_error(top, e.what());
  } catch (const app::Interrupted& e) {
    // Whatever was being written was removed as the exception unwound: say so.
    std::fprintf(stderr, "headtrack: %s; nothing was left half-written\n", e.what());
    return app::interrupted_exit_status();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "headtrack: error: out of memory\n");
    return app::kExitRuntimeError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "headtrack: error: %s\n", app::user_message(e).c_str());
    return app::kExitRuntimeError;
  }
  // A command that ends on a signal with what it has (track, a live record) finished its outputs and its
  // report; the status still says that it was interrupted (130 SIGINT, 143 SIGTERM).
  return app::interrupted() ? app::interrupted_exit_status() : app::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  headtrack::app::install_interrupt_handlers();
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "headtrack: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "headtrack: error: unknown failure\n");
  }
  return headtrack::app::kExitRuntimeError;
}
