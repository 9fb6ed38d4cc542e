// headtrack: one program, one subcommand per job (DESIGN.md, "Interfaces that others rely on").
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "cli.hpp"
#include "headtrack/kernels/cpu.hpp"
#include "interrupt.hpp"
#include "io/limits.hpp"

namespace {

int run(int argc, char** argv) {
  namespace k = headtrack::kernels;
  CLI::App app{"headtrack: markerless stereo head tracker (two grayscale cameras, 3D head position over UDP)",
               "headtrack"};
  app.set_version_flag("--version", "headtrack " HEADTRACK_VERSION);
  app.require_subcommand(1);
  std::string cpu;
  app.add_option("--cpu", cpu,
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
  app.add_option("--max-frame-side", max_side,
                 "Largest frame width or height any input may have, in pixels (default 8192)")
      ->check(CLI::Range(16, 1 << 20))
      ->each([](const std::string& v) {
        auto l = headtrack::io::input_limits();
        l.max_frame_side = std::stoi(v);
        headtrack::io::set_input_limits(l);
      });
  app.add_option("--max-frame-pixels", max_pixels,
                 "Largest frame any input may have, in pixels (default 8388608 = 8 Mpx)")
      ->check(CLI::Range(int64_t{256}, int64_t{1} << 32))
      ->each([](const std::string& v) {
        auto l = headtrack::io::input_limits();
        l.max_frame_pixels = std::stoll(v);
        headtrack::io::set_input_limits(l);
      });

  headtrack::app::add_registered_commands(app);

  try {
    const auto env = k::level_from_environment();
    if (!env.error.empty()) throw headtrack::app::Error(env.error);
    if (!env.warning.empty()) std::fprintf(stderr, "headtrack: warning: %s\n", env.warning.c_str());
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const headtrack::app::Interrupted& e) {
    // Whatever was being written was removed as the exception unwound: say so.
    std::fprintf(stderr, "headtrack: %s; nothing was left half-written\n", e.what());
    return headtrack::app::interrupted_exit_status();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "headtrack: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "headtrack: error: %s\n", headtrack::app::user_message(e).c_str());
    return 1;
  }
  // A command that ends on a signal with what it has (track, a live record) finished its outputs and its
  // report; the status still says that it was interrupted.
  return headtrack::app::interrupted_exit_status();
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
  return 1;
}
