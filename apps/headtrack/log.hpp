// The program's messages on stderr, through spdlog, at the level the global flags choose:
//   --quiet     warnings and errors only (no progress line, no notes)
//   (default)   notes (info) and warnings; the progress line on a terminal
//   --verbose   also what each command opened and chose (debug): sources, calibration, profile, the
//               tracker config in force, kernels, graph settings, UDP endpoints
// Lines read "headtrack: LEVEL: message" ("headtrack: warning: ..."); a progress line being drawn is
// cleared first, so a message never lands in the middle of it. A command's results (reports, tables,
// the files it wrote) go to stdout whatever the level.
#pragma once

#include <spdlog/spdlog.h>

#include <string_view>

namespace headtrack::app::log {

enum class Level { quiet, normal, verbose };

// Installs the stderr logger at `level` (main() calls it once the flags are parsed; before that the
// level is normal).
void init(Level level);
Level level();

// The progress display (progress.hpp) says whether it has a line drawn, so a message can clear it.
void set_progress_drawn(bool drawn);

template <typename... Args>
void info(spdlog::format_string_t<Args...> f, Args&&... args) {
  spdlog::info(f, std::forward<Args>(args)...);
}
template <typename... Args>
void debug(spdlog::format_string_t<Args...> f, Args&&... args) {
  spdlog::debug(f, std::forward<Args>(args)...);
}
template <typename... Args>
void warn(spdlog::format_string_t<Args...> f, Args&&... args) {
  spdlog::warn(f, std::forward<Args>(args)...);
}
inline void info_line(std::string_view line) {
  spdlog::info("{}", line);
}

}  // namespace headtrack::app::log
