// headtrack: one program, one subcommand per job (DESIGN.md, "Interfaces that others rely on").
#include <cstdio>
#include <exception>

#include "cli.hpp"
#include "headtrack/kernels/cpu.hpp"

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
      ->each([](const std::string& v) { k::select_level(*k::parse_level(v)); });

  headtrack::app::add_registered_commands(app);

  try {
    const auto env = k::level_from_environment();
    if (!env.error.empty()) throw headtrack::app::Error(env.error);
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "headtrack: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "headtrack: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "headtrack: error: unknown failure\n");
  }
  return 1;
}
