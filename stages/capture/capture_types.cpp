#include "capture/capture_types.hpp"

#include <numeric>

namespace headtrack::capture {

const char* frame_drop_name(FrameDrop reason) {
  switch (reason) {
    case FrameDrop::kIncomplete:
      return "incomplete";
    case FrameDrop::kBadFormat:
      return "bad_format";
    case FrameDrop::kUnpaired:
      return "unpaired";
    case FrameDrop::kStale:
      return "stale";
    case FrameDrop::kPartnerLost:
      return "partner_lost";
    case FrameDrop::kStartup:
      return "startup";
    case FrameDrop::kCount:
      break;
  }
  return "unknown";
}

int64_t CaptureStats::dropped_total() const {
  return std::accumulate(dropped.begin(), dropped.end(), int64_t{0});
}

}  // namespace headtrack::capture
