#include "io/frame_source.hpp"

#include <cctype>
#include <filesystem>
#include <utility>

#include "io/recording.hpp"
#include "io/sources.hpp"

namespace headtrack::io {

namespace fs = std::filesystem;

namespace {

// "a,b" -> {a, b}; the spelling has exactly one comma (file names with commas cannot be given).
std::pair<std::string, std::string> split_pair(const std::string& spec, const std::string& prefix,
                                               const std::string& rest) {
  const size_t comma = rest.find(',');
  if (comma == std::string::npos || rest.find(',', comma + 1) != std::string::npos || comma == 0 ||
      comma + 1 == rest.size()) {
    throw InputError("source '" + spec + "': expected " + prefix + "LEFT,RIGHT (two names, one comma)");
  }
  return {rest.substr(0, comma), rest.substr(comma + 1)};
}

// A "word:" at the start that names a source kind (letters, digits, '-', '_').
std::string prefix_of(const std::string& spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos || colon == 0) return {};
  for (size_t i = 0; i < colon; ++i) {
    const unsigned char c = static_cast<unsigned char>(spec[i]);
    if (!std::isalnum(c) && c != '-' && c != '_') return {};
  }
  return spec.substr(0, colon + 1);
}

std::unique_ptr<FrameSource> open_recording_folder(const std::string& spec, const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError("source '" + spec + "': " + dir.string() + " does not exist");
  if (!fs::is_directory(dir, ec)) {
    throw InputError(
        "source '" + spec + "': " + dir.string() +
        " is a file, not a recording folder (for videos use video:LEFT,RIGHT or sbs:FILE, for images "
        "images:LEFT,RIGHT)");
  }
  return std::make_unique<RecordingSource>(dir);
}

}  // namespace

std::unique_ptr<FrameSource> open_source(const std::string& spec) {
  return open_source(spec, SourceOptions{});
}

std::unique_ptr<FrameSource> open_source(const std::string& spec, const SourceOptions& options) {
  if (spec.empty()) throw InputError("empty source name");
  if (options.fps < 0) throw InputError("source '" + spec + "': frame rate must be positive");
  const std::string prefix = prefix_of(spec);
  const std::string rest = spec.substr(prefix.size());
  if (prefix == "video:") {
    const auto [left, right] = split_pair(spec, prefix, rest);
    return detail::open_video_pair(left, right, options.fps);
  }
  if (prefix == "sbs:") {
    if (rest.empty()) throw InputError("source '" + spec + "': expected sbs:FILE");
    return detail::open_side_by_side(rest, options.fps);
  }
  if (prefix == "images:") {
    const auto [left, right] = split_pair(spec, prefix, rest);
    return detail::open_image_pair(left, right, options.fps);
  }
  if (prefix == "recording:") {
    if (rest.empty()) throw InputError("source '" + spec + "': expected recording:DIR");
    return open_recording_folder(spec, rest);
  }
  // A path that really exists wins over a prefix-looking name ("take:2" as a folder name).
  std::error_code ec;
  if (prefix.empty() || fs::exists(spec, ec)) return open_recording_folder(spec, spec);
  throw UnknownSourceKind("source '" + spec + "': unknown source type '" + prefix + "' (expected " +
                          std::string(kFileSourceSpellings) + ")");
}

}  // namespace headtrack::io
