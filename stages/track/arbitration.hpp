// Arbitration between the left and the right recognizer (thesis 5.2 (7)): each side's recognition of a
// frame over all levels gives a candidate; the tracker locks on the side that arbitration picks and
// tracks it in that camera's images from then on.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "base/vocabulary.hpp"

namespace headtrack::track {

// One side's recognition over all levels.
struct SideCandidate {
  bool found = false;  // at or under the threshold, and passed the background test
  bool background_rejected = false;
  int level = -1;
  cv::Point position{-1, -1};  // window centre at `level`
  uint32_t sad = UINT32_MAX;
  double confidence = 100.0;
  uint64_t evaluations = 0;
};

// The found side with the better recognizer confidence (the lower SAD; both sides' windows have the
// trained size, so SADs compare), the left one on a tie; kNone when neither side found the user.
Side arbitrate(const SideCandidate& left, const SideCandidate& right);

}  // namespace headtrack::track
