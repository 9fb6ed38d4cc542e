#include "io/frame_source.hpp"

#include <cctype>
#include <filesystem>
#include <utility>

#include "capture/capture_types.hpp"
#include "io/recording.hpp"
#include "io/sources.hpp"
#if defined(HEADTRACK_HAVE_ARAVIS)
#include "capture/aravis/aravis_source.hpp"
#endif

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
  if (capture::is_camera_spec(spec)) {
#if defined(HEADTRACK_HAVE_ARAVIS)
    capture::CaptureOptions capture_options;
    if (options.fps > 0) capture_options.fps = options.fps;
    return capture::open_aravis(spec, capture_options);
#else
    throw InputError("source '" + spec +
                     "': live cameras need a build with Aravis (HEADTRACK_WITH_ARAVIS=ON)");
#endif
  }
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
  throw InputError(
      "source '" + spec + "': unknown source type '" + prefix +
      "' (expected a recording folder, recording:DIR, video:LEFT,RIGHT, sbs:FILE, images:LEFT,RIGHT, "
      "aravis:LEFT,RIGHT or aravis-sbs:CAM)");
}

}  // namespace headtrack::io
