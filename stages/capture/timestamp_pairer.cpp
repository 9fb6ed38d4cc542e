#include "capture/timestamp_pairer.hpp"

#include <cstdlib>

namespace headtrack::capture {

TimestampPairer::TimestampPairer(int64_t max_skew_ns, size_t max_pending)
    : max_skew_ns_(max_skew_ns), max_pending_(max_pending < 1 ? 1 : max_pending) {}

void TimestampPairer::push(Side side, StampedFrame frame, std::vector<DroppedFrame>& dropped) {
  auto& q = queue(side);
  if (!q.empty() && frame.timestamp_ns < q.back().timestamp_ns) {
    dropped.push_back({side, frame, FrameDrop::kUnpaired});
    return;
  }
  q.push_back(frame);
  while (q.size() > max_pending_) {
    dropped.push_back({side, q.front(), FrameDrop::kUnpaired});
    q.pop_front();
  }
}

std::optional<FramePair> TimestampPairer::take(std::vector<DroppedFrame>& dropped) {
  auto& l = queue(Side::kLeft);
  auto& r = queue(Side::kRight);
  std::optional<FramePair> best;
  while (!l.empty() && !r.empty()) {
    const int64_t tl = l.front().timestamp_ns;
    const int64_t tr = r.front().timestamp_ns;
    if (std::llabs(tl - tr) <= max_skew_ns_) {
      if (best) {  // a newer pair is here: the one found before is stale
        dropped.push_back({Side::kLeft, best->left, FrameDrop::kStale});
        dropped.push_back({Side::kRight, best->right, FrameDrop::kStale});
      }
      best = FramePair{l.front(), r.front()};
      l.pop_front();
      r.pop_front();
    } else if (tl < tr) {
      // Every right frame still to come is newer than tr, so this left frame has no partner.
      dropped.push_back({Side::kLeft, l.front(), FrameDrop::kUnpaired});
      l.pop_front();
    } else {
      dropped.push_back({Side::kRight, r.front(), FrameDrop::kUnpaired});
      r.pop_front();
    }
  }
  return best;
}

void TimestampPairer::clear(Side side, FrameDrop reason, std::vector<DroppedFrame>& dropped) {
  for (const auto& f : queue(side)) dropped.push_back({side, f, reason});
  queue(side).clear();
}

}  // namespace headtrack::capture
