// One writer of the marked sections of bench/RESULTS.md: each benchmark program owns the text between
// `<!-- NAME:begin -->` and `<!-- NAME:end -->` and replaces it (or appends the section), keeping the
// rest of the file; the file is replaced whole through a temporary (io::write_file_atomically).
// Used by bench_pipeline, bench_training and `headtrack bench-kernels`.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "io/atomic_file.hpp"

namespace headtrack::bench {

inline void write_results_section(const std::filesystem::path& file, const std::string& name,
                                  const std::string& body) {
  const std::string begin = "<!-- " + name + ":begin -->", end = "<!-- " + name + ":end -->";
  std::string text;
  if (std::filesystem::exists(file)) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot read");
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string section = begin + "\n" + body + end;
  const auto b = text.find(begin), e = text.find(end);
  if (b != std::string::npos && e != std::string::npos && e > b) {
    text.replace(b, e + end.size() - b, section);
  } else if (b != std::string::npos || e != std::string::npos) {
    throw std::runtime_error(file.string() + ": has only one of the markers " + begin + " and " + end);
  } else {
    if (!text.empty() && text.back() != '\n') text += '\n';
    if (!text.empty()) text += '\n';
    text += section + "\n";
  }
  io::write_file_atomically(file, text);
}

}  // namespace headtrack::bench
