#include "capture/capture_types.hpp"

#include <numeric>

#include "io/frame_source.hpp"

namespace headtrack::capture {

namespace {
constexpr const char* kPairPrefix = "aravis:";
constexpr const char* kSbsPrefix = "aravis-sbs:";

bool starts_with(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}
}  // namespace

bool is_camera_spec(const std::string& spec) {
  return starts_with(spec, kPairPrefix) || starts_with(spec, kSbsPrefix);
}

CameraSpec parse_camera_spec(const std::string& spec) {
  CameraSpec out;
  if (starts_with(spec, kSbsPrefix)) {
    out.layout = CameraSpec::Layout::kSideBySide;
    out.left = spec.substr(std::string(kSbsPrefix).size());
    if (out.left.empty() || out.left.find(',') != std::string::npos)
      throw io::InputError("input '" + spec + "': aravis-sbs: takes one camera (id, serial or address)");
    return out;
  }
  if (!starts_with(spec, kPairPrefix))
    throw io::InputError("input '" + spec + "': a camera input starts with aravis: or aravis-sbs:");
  const std::string rest = spec.substr(std::string(kPairPrefix).size());
  const auto comma = rest.find(',');
  if (comma == std::string::npos || rest.find(',', comma + 1) != std::string::npos)
    throw io::InputError("input '" + spec +
                         "': expected aravis:LEFT,RIGHT (two cameras by id, serial or address)");
  out.left = rest.substr(0, comma);
  out.right = rest.substr(comma + 1);
  if (out.left.empty() || out.right.empty())
    throw io::InputError("input '" + spec + "': a camera name is empty (expected aravis:LEFT,RIGHT)");
  if (out.left == out.right)
    throw io::InputError("input '" + spec + "': left and right name the same camera '" + out.left + "'");
  return out;
}

const char* drop_reason_name(DropReason reason) {
  switch (reason) {
    case DropReason::kIncomplete:
      return "incomplete";
    case DropReason::kBadFormat:
      return "bad_format";
    case DropReason::kUnpaired:
      return "unpaired";
    case DropReason::kStale:
      return "stale";
    case DropReason::kPartnerLost:
      return "partner_lost";
    case DropReason::kStartup:
      return "startup";
    case DropReason::kCount:
      break;
  }
  return "unknown";
}

int64_t CaptureStats::dropped_total() const {
  return std::accumulate(dropped.begin(), dropped.end(), int64_t{0});
}

}  // namespace headtrack::capture
