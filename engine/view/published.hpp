// What a view's encoder thread publishes for the server's threads (live_view.hpp, training_view.hpp):
// the last few frames, each its two JPEGs and its state JSON, so that a page that asks for the images of
// the state it got gets those, or the newest ones once they are gone. The owner locks around it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "base/vocabulary.hpp"

namespace headtrack::engine::view {

struct Published {
  int64_t seq = 0;
  std::shared_ptr<const std::string> left, right;
  std::string state;
};

class PublishedFrames {
 public:
  static constexpr size_t kKept = 4;

  void push(Published p) {
    frames_.push_back(std::move(p));
    while (frames_.size() > kKept) frames_.pop_front();
  }
  bool empty() const { return frames_.empty(); }
  Published& newest() { return frames_.back(); }
  // Frame `seq`, or the newest when it is gone; null before the first.
  const Published* find(int64_t seq) const {
    if (frames_.empty()) return nullptr;
    for (const auto& p : frames_)
      if (p.seq == seq) return &p;
    return &frames_.back();
  }
  std::optional<std::string> state(int64_t seq) const {
    const Published* p = find(seq);
    return p != nullptr ? std::optional<std::string>(p->state) : std::nullopt;
  }
  std::shared_ptr<const std::string> jpeg(Side side, int64_t seq) const {
    const Published* p = find(seq);
    if (p == nullptr) return nullptr;
    return side == Side::kLeft ? p->left : p->right;
  }

 private:
  std::deque<Published> frames_;
};

}  // namespace headtrack::engine::view
