#include "capture/aravis/trigger_moments.hpp"

#include <algorithm>
#include <stdexcept>

namespace headtrack::capture {

TriggerMoments::TriggerMoments(int64_t window_ns) : window_ns_(window_ns) {
  if (window_ns <= 0) throw std::invalid_argument("trigger moments: the window must be positive");
}

TriggerMoments::Moment TriggerMoments::take(const void* camera, int64_t time_ns) {
  std::lock_guard lock(mutex_);
  const bool joins = started_ && time_ns - began_ns_ <= window_ns_ &&
                     std::find(taken_.begin(), taken_.end(), camera) == taken_.end();
  if (!joins) {
    stamp_ns_ = started_ ? std::max(time_ns, stamp_ns_ + window_ns_) : time_ns;
    current_ = started_ ? current_ + 1 : 0;
    started_ = true;
    began_ns_ = time_ns;
    taken_.clear();
  }
  taken_.push_back(camera);
  return {current_, stamp_ns_};
}

}  // namespace headtrack::capture
