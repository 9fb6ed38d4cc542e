#include "capture/capture_types.hpp"

#include <numeric>

namespace headtrack::capture {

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
