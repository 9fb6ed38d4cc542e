#include <algorithm>
#include <cmath>
#include <set>

#include "room/room.hpp"

namespace headtrack::room {

Fuser::Fuser(const Room& room, FuserOptions options) : room_(room), o_(options), rigs_(room.rigs.size()) {}

double Fuser::weight(const RigSample& s) const {
  if (!s.valid) return 0;
  const double e = std::clamp(s.edge_distance / o_.edge_ramp, 0.0, 1.0);
  const double edge = e * e * (3 - 2 * e);  // smoothstep: no kink where the ramp starts or ends
  const double c = std::max(0.0, s.confidence) / o_.confidence_half;
  // A floor, so a rig alone at its view's edge still gives the pose (alone, any weight is all of it).
  return std::max(edge, 1e-3) / (1 + c * c);
}

void Fuser::add(size_t rig, const RigSample& s) {
  auto& held = rigs_.at(rig).held;
  if (!held.empty() && s.stamp_ns <= held.back().stamp_ns) {
    ++out_of_order_;
    return;
  }
  held.push_back(s);
}

void Fuser::end(size_t rig) {
  rigs_.at(rig).ended = true;
}

FusedPose Fuser::fuse(int64_t stamp) {
  FusedPose f;
  f.stamp_ns = stamp;
  f.weights.assign(rigs_.size(), 0.0);
  // Each rig's latest sample at or before the stamp, in the room.
  std::vector<cv::Vec3d> at(rigs_.size());
  std::vector<const RigSample*> use(rigs_.size(), nullptr);
  for (size_t r = 0; r < rigs_.size(); ++r) {
    const RigSample* latest = nullptr;
    for (const auto& s : rigs_[r].held)
      if (s.stamp_ns <= stamp) latest = &s;
    if (latest == nullptr || stamp - latest->stamp_ns > o_.max_age_ns || weight(*latest) <= 0) continue;
    use[r] = latest;
    at[r] = room_.rigs[r].to_room(latest->position_mm);
  }
  // The gate: rigs far from the last fused position are left out while another one is near it.
  if (last_valid_ && stamp - last_valid_->stamp_ns <= o_.gate_age_ns) {
    std::vector<bool> near(rigs_.size(), false);
    bool any_near = false;
    for (size_t r = 0; r < rigs_.size(); ++r)
      if (use[r] != nullptr && cv::norm(at[r] - last_valid_->position_mm) <= o_.gate_mm)
        near[r] = any_near = true;
    for (size_t r = 0; r < rigs_.size() && any_near; ++r)
      if (!near[r] && use[r] != nullptr) {
        use[r] = nullptr;
        ++gated_;
      }
  }
  double total = 0;
  cv::Vec3d sum{0, 0, 0};
  double confidence = 0;
  for (size_t r = 0; r < rigs_.size(); ++r) {
    if (use[r] == nullptr) continue;
    const double w = weight(*use[r]);
    f.weights[r] = w;
    total += w;
    sum += w * at[r];
    confidence += w * use[r]->confidence;
  }
  if (total > 0) {
    f.valid = true;
    f.position_mm = sum / total;
    f.confidence = confidence / total;
    for (double& w : f.weights) w /= total;
    last_valid_ = f;
  }
  return f;
}

std::vector<FusedPose> Fuser::emit(bool all) {
  // A stamp is complete when every rig still publishing has reached it.
  int64_t complete = INT64_MAX;
  for (const auto& r : rigs_) {
    if (all || r.ended) continue;
    complete = std::min(complete, r.held.empty() ? INT64_MIN : r.held.back().stamp_ns);
  }
  std::set<int64_t> stamps;
  for (const auto& r : rigs_)
    for (const auto& s : r.held)
      if (s.stamp_ns > last_emitted_ && s.stamp_ns <= complete) stamps.insert(s.stamp_ns);
  std::vector<FusedPose> out;
  for (const int64_t t : stamps) {
    out.push_back(fuse(t));
    last_emitted_ = t;
  }
  // Keep each rig's latest sample at or before the last stamp fused (the next stamps may use it).
  for (auto& r : rigs_) {
    size_t keep = 0;
    while (keep + 1 < r.held.size() && r.held[keep + 1].stamp_ns <= last_emitted_) ++keep;
    r.held.erase(r.held.begin(), r.held.begin() + static_cast<std::ptrdiff_t>(keep));
  }
  return out;
}

std::vector<FusedPose> Fuser::take_ready() {
  return emit(false);
}
std::vector<FusedPose> Fuser::flush() {
  return emit(true);
}

}  // namespace headtrack::room
