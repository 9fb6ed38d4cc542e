// The graph's one feedback edge (DESIGN.md, "The graph"): after a frame's output, the face the tracker
// found goes to the region planner (capture/roi_planner.hpp), and the regions it asks for go back to
// the live source, which applies them on its reading thread at the start of its next read. The graph
// runner wires it as a node after the output stage (GraphOptions::region_feedback); this class is the
// hand-over between that node and the reading thread: one lock, taken once a frame by each side,
// never held across a camera call.
#pragma once

#include <mutex>
#include <optional>

#include "capture/live_source.hpp"
#include "capture/roi_planner.hpp"
#include "track/tracker.hpp"

namespace headtrack::engine::flow {

// The planner's view of one frame's result.
capture::FaceObservation face_observation(const track::Pose& pose);

class RegionFeedback final : public capture::RegionSource {
 public:
  explicit RegionFeedback(const capture::RoiPlanner& planner) : requests_(planner) {}

  // The graph's side: after each frame's output, in frame order.
  void observe(const track::Pose& pose);
  void observe(const capture::FaceObservation& face);
  // The reading thread's side.
  std::optional<capture::StereoRegions> take() override;

  capture::RegionRequests::Stats stats() const;

 private:
  mutable std::mutex mutex_;
  capture::RegionRequests requests_;
  std::optional<capture::StereoRegions> pending_;
};

}  // namespace headtrack::engine::flow
