#include "track/arbitration.hpp"

namespace headtrack::track {

Side arbitrate(const SideCandidate& left, const SideCandidate& right) {
  if (left.found && (!right.found || left.sad <= right.sad)) return Side::kLeft;
  if (right.found) return Side::kRight;
  return Side::kNone;
}

}  // namespace headtrack::track
