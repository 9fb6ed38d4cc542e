// What every fuzz target shares (libFuzzer, clang -fsanitize=fuzzer,address,undefined): a private
// scratch folder, the input written to a file there (the loaders read paths), small frame limits so
// that a valid input stays fast, and the rule that a loader may refuse its input only with
// io::InputError (or the module's own error type): any other exception, a crash, a leak, undefined
// behaviour or a timeout is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/limits.hpp"

namespace headtrack::fuzz {

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const auto p = std::filesystem::temp_directory_path() / ("headtrack-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    // Frames of at most 256 px a side and 64 K pixels: every loader's size check is still reached, and a
    // valid input cannot take the fuzzer's whole time budget.
    io::InputLimits l;
    l.max_frame_side = 256;
    l.max_frame_pixels = 1 << 16;
    io::set_input_limits(l);
    io::set_notice_handler([](const std::string&) {});
    return p;
  }();
  return dir;
}

inline std::filesystem::path write_input(const std::string& name, const uint8_t* data, size_t size) {
  const auto p = scratch() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

// Splits the input at the first "\n====\n" (two files from one input: e.g. meta.yml and timestamps.csv).
inline std::pair<std::string_view, std::string_view> split2(const uint8_t* data, size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const size_t at = all.find("\n====\n");
  if (at == std::string_view::npos) return {all, {}};
  return {all.substr(0, at), all.substr(at + 6)};
}

inline void write_text(const std::filesystem::path& p, std::string_view text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(text.data(), static_cast<std::streamsize>(text.size()));
}

}  // namespace headtrack::fuzz

// A refusal the loader is allowed to make.
#define HEADTRACK_FUZZ_ALLOWED(...)          \
  catch (const headtrack::io::InputError&) { \
  }
