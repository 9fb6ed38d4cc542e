#include "input/open_input.hpp"

#include "capture/backend.hpp"

namespace headtrack::input {

namespace {

std::string camera_spellings() {
  std::string s;
  for (const auto* b : capture::camera_backends()) {
    s += ", " + b->name + ":LEFT,RIGHT";
    if (b->side_by_side) s += ", " + b->name + "-sbs:CAM";
  }
  return s;
}

}  // namespace

bool is_camera_input(const std::string& spec) {
  return capture::is_camera_spec(spec);
}

std::string input_spellings() {
  return std::string(io::kFileSourceSpellings) + camera_spellings();
}

Input open_input(const std::string& spec, const InputOptions& options) {
  Input in;
  if (capture::is_camera_spec(spec)) {
    auto live = capture::open_cameras(spec, options.cameras);
    in.live = live.get();
    in.source = std::move(live);
    return in;
  }
  try {
    in.source = io::open_source(spec, options.files);
  } catch (const io::UnknownSourceKind&) {
    const size_t colon = spec.find(':');
    throw io::InputError("source '" + spec + "': unknown source type '" + spec.substr(0, colon + 1) +
                         "' (expected " + input_spellings() + ")");
  }
  return in;
}

}  // namespace headtrack::input
