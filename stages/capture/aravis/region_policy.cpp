#include "capture/aravis/region_policy.hpp"

#include <algorithm>

namespace headtrack::capture {

cv::Rect round_region(const cv::Rect& wanted, const RegionIncrements& inc, cv::Size full) {
  const int ix = inc.offset.width, iy = inc.offset.height;
  const int iw = inc.size.width, ih = inc.size.height;
  const int x = wanted.x / ix * ix, y = wanted.y / iy * iy;
  int w = (wanted.br().x - x + iw - 1) / iw * iw, h = (wanted.br().y - y + ih - 1) / ih * ih;
  w = std::min(w, full.width - x);
  h = std::min(h, full.height - y);
  return {x, y, w, h};
}

std::optional<cv::Point> move_target(const cv::Rect& present, const cv::Rect& wanted,
                                     const RegionIncrements& inc, cv::Size full) {
  if (present.empty() || wanted.empty()) return std::nullopt;
  const int x = wanted.x / inc.offset.width * inc.offset.width;
  const int y = wanted.y / inc.offset.height * inc.offset.height;
  const auto same_size = [](int have, int want, int offset_step, int size_step) {
    return have >= want && have <= want + offset_step - 1 + size_step - 1;
  };
  if (!same_size(present.width, wanted.width, inc.offset.width, inc.size.width) ||
      !same_size(present.height, wanted.height, inc.offset.height, inc.size.height))
    return std::nullopt;
  if (x + present.width < wanted.br().x || y + present.height < wanted.br().y ||
      x + present.width > full.width || y + present.height > full.height)
    return std::nullopt;
  return cv::Point(x, y);
}

double region_rate(bool windowed, double fps, double roi_fps,
                   const std::array<std::optional<double>, 2>& bounds) {
  if (!windowed) return fps;
  double asked = roi_fps;
  for (const auto& b : bounds)
    if (b) asked = std::min(asked, *b);
  return asked;
}

RateBook::RateBook(double fps, std::array<double, 2> taken, const cv::Rect& left, const cv::Rect& right) {
  CaptureStats::RateSetting start;
  start.asked = fps;
  start.taken = taken;
  start.times_set = 1;
  rates_.push_back(start);
  settings_.push_back({left, right, 0});
}

void RateBook::set_rate(double asked, std::array<double, 2> taken, std::array<bool, 2> connected) {
  size_t index = 0;
  while (index < rates_.size() && rates_[index].asked != asked) ++index;
  if (index == rates_.size()) rates_.push_back({asked, {}, 0, 0});
  auto& entry = rates_[index];
  for (size_t i = 0; i < 2; ++i)
    if (connected[i]) entry.taken[i] = taken[i];
  entry.times_set++;
  if (index != present_) changes_++;
  present_ = index;
}

void RateBook::note_regions(const cv::Rect& left, const cv::Rect& right) {
  settings_.push_back({left, right, present_});
  while (settings_.size() > 16) settings_.pop_front();
}

void RateBook::count_pair(const cv::Rect& left_roi, const cv::Rect& right_roi) {
  // A move changes the regions (one camera's, or both a frame apart) without changing the rate, so the
  // halves of a pair read across a move may match two settings; the pair counts at the rate when both
  // halves' settings have the same one.
  const auto find = [this](const cv::Rect& region, cv::Rect Setting::*side) -> const Setting* {
    const Setting* same_size = nullptr;
    for (auto it = settings_.rbegin(); it != settings_.rend(); ++it) {
      if ((*it).*side == region) return &*it;
      if (same_size == nullptr && ((*it).*side).size() == region.size()) same_size = &*it;
    }
    return same_size;
  };
  const Setting* left = find(left_roi, &Setting::left);
  const Setting* right = find(right_roi, &Setting::right);
  if (left != nullptr && right != nullptr && left->rate == right->rate)
    rates_[left->rate].pairs++;
  else
    unknown_++;
}

void RateBook::count_present() {
  rates_[present_].pairs++;
}

void RateBook::fill(CaptureStats& stats) const {
  stats.rates = rates_;
  stats.rate_changes = changes_;
  stats.rate_unknown = unknown_;
}

}  // namespace headtrack::capture
