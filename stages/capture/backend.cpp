#include "capture/backend.hpp"

#include <algorithm>
#include <map>

#include "io/frame_source.hpp"

namespace headtrack::capture {

namespace {

constexpr std::string_view kSideBySideSuffix = "-sbs";

std::map<std::string, CameraBackend>& registry() {
  static std::map<std::string, CameraBackend> backends;
  return backends;
}

// The word before ':' ("" without one), and whether it carries the side-by-side suffix.
struct Prefix {
  std::string backend;
  bool side_by_side = false;
  std::string rest;  // after ':'
};

Prefix split_prefix(const std::string& spec) {
  Prefix p;
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return p;
  std::string word = spec.substr(0, colon);
  if (word.size() > kSideBySideSuffix.size() &&
      std::string_view(word).substr(word.size() - kSideBySideSuffix.size()) == kSideBySideSuffix) {
    p.side_by_side = true;
    word.resize(word.size() - kSideBySideSuffix.size());
  }
  p.backend = word;
  p.rest = spec.substr(colon + 1);
  return p;
}

std::string backend_list() {
  std::string names;
  for (const auto* b : camera_backends()) names += (names.empty() ? "" : ", ") + b->name + ":";
  return names.empty() ? "none" : names;
}

}  // namespace

BackendRegistration::BackendRegistration(CameraBackend backend) {
  std::string name = backend.name;
  registry().insert_or_assign(std::move(name), std::move(backend));
}

std::vector<const CameraBackend*> camera_backends() {
  std::vector<const CameraBackend*> out;
  for (const auto& [name, b] : registry()) out.push_back(&b);
  return out;
}

const CameraBackend* find_backend(const std::string& name) {
  const auto it = registry().find(name);
  return it == registry().end() ? nullptr : &it->second;
}

bool is_camera_spec(const std::string& spec) {
  const Prefix p = split_prefix(spec);
  const CameraBackend* b = p.backend.empty() ? nullptr : find_backend(p.backend);
  return b != nullptr && (!p.side_by_side || b->side_by_side);
}

CameraSpec parse_camera_spec(const std::string& spec) {
  const Prefix p = split_prefix(spec);
  if (p.backend.empty())
    throw io::InputError("input '" + spec + "': a camera input starts with its backend, NAME:LEFT,RIGHT");
  CameraSpec out;
  out.backend = p.backend;
  const std::string pair = p.backend + ":";
  if (p.side_by_side) {
    out.layout = CameraSpec::Layout::kSideBySide;
    out.left = p.rest;
    if (out.left.empty() || out.left.find(',') != std::string::npos)
      throw io::InputError("input '" + spec + "': " + p.backend + std::string(kSideBySideSuffix) +
                           ": takes one camera (id, serial or address)");
    return out;
  }
  const auto comma = p.rest.find(',');
  if (comma == std::string::npos || p.rest.find(',', comma + 1) != std::string::npos)
    throw io::InputError("input '" + spec + "': expected " + pair +
                         "LEFT,RIGHT (two cameras by id, serial or address)");
  out.left = p.rest.substr(0, comma);
  out.right = p.rest.substr(comma + 1);
  if (out.left.empty() || out.right.empty())
    throw io::InputError("input '" + spec + "': a camera name is empty (expected " + pair + "LEFT,RIGHT)");
  if (out.left == out.right)
    throw io::InputError("input '" + spec + "': left and right name the same camera '" + out.left + "'");
  return out;
}

std::unique_ptr<LiveSource> open_cameras(const std::string& spec, const CaptureOptions& options) {
  const Prefix p = split_prefix(spec);
  const CameraBackend* b = p.backend.empty() ? nullptr : find_backend(p.backend);
  if (b == nullptr)
    throw io::InputError("input '" + spec + "': no camera backend '" + p.backend +
                         ":' in this build (camera backends: " + backend_list() + ")");
  if (p.side_by_side && !b->side_by_side)
    throw io::InputError("input '" + spec + "': the " + b->name + " backend takes no side-by-side camera");
  return b->open(parse_camera_spec(spec), options);
}

}  // namespace headtrack::capture
