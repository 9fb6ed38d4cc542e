// Several rigs, one room (thesis 7.2, "multiple viewpoints"): where each rig sits in the room, and the
// fusion of their poses into one pose per user in the room frame.
//
// A room file (YAML, OpenCV FileStorage) names each rig, the ROS 2 topic its `track --dds` publishes,
// and its placement, the rigid transform from the rig's frame (its left rectified camera: x right,
// y down, z forward, mm) into the room's: p_room = R * p_rig + t.
//
//   %YAML:1.0
//   rigs:
//     - name: rig_a            # header.frame_id of its samples (track --dds-frame)
//       topic: rig_a/pose      # its ROS 2 pose topic (track --dds TOPIC); fuse reads TOPIC/state
//       t_mm: [0, 0, 0]        # the rig's origin in the room, mm
//       R: [1, 0, 0,  0, 1, 0,  0, 0, 1]   # row-major, a rotation (default identity)
//     - name: rig_b
//       topic: rig_b/pose
//       t_mm: [350, 0, 0]
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace headtrack::room {

struct RigPlacement {
  std::string name;
  std::string topic;
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t_mm{0, 0, 0};
  cv::Vec3d to_room(const cv::Vec3d& rig_mm) const { return R * rig_mm + t_mm; }
};

struct Room {
  std::vector<RigPlacement> rigs;
  // The rig of this name, or nullptr.
  const RigPlacement* find(const std::string& name) const;
};

// Reads a room file. Throws io::InputError naming the file and what is wrong: no rigs, a rig without a
// name or topic, two rigs of one name or topic, t_mm not 3 numbers, R not 9 numbers or not a rotation
// (orthonormal within 1e-6, determinant +1).
Room load_room(const std::filesystem::path& path);
// Writes it (to a temporary name, then renamed).
void save_room(const std::filesystem::path& path, const Room& room);

// One rig's sample as the fuser sees it (TrackState of its DDS topic).
struct RigSample {
  int64_t stamp_ns = 0;       // the camera's time of the frame
  bool valid = false;         // a 3D position
  double confidence = 100;    // percent, 0 perfect
  double edge_distance = -1;  // face widths from the image's nearest edge, < 0 not located
  cv::Vec3d position_mm;      // in the rig's frame
};

struct FusedPose {
  int64_t stamp_ns = 0;
  bool valid = false;
  cv::Vec3d position_mm;        // in the room
  std::vector<double> weights;  // each rig's share (sums to 1 when valid)
  double confidence = 100;      // the weighted confidence of the rigs that contributed
};

struct FuserOptions {
  // A rig's weight rises from 0 at the edge of its view to full at this many face widths from it
  // (smoothstep), so a user walking out of one rig's view into another's is handed over gradually.
  double edge_ramp = 0.6;
  // Confidence (percent, 0 perfect) at which a rig's weight halves: weight x 1 / (1 + (c / c_half)^2).
  double confidence_half = 8;
  // A rig's latest sample counts for a stamp when it is at most this much older.
  int64_t max_age_ns = 50'000'000;
  // A rig whose position is farther than this from the last fused one (a stereo match gone wrong at
  // its view's edge, another face) is left out while another rig is within it; when none is, all count
  // (the user reappears, or every rig moved on together).
  double gate_mm = 150;
  // The last fused position gates only while it is at most this much older.
  int64_t gate_age_ns = 200'000'000;
};

// Fuses the rigs' samples by camera time, deterministically whatever order they arrive in: a stamp is
// fused once every rig still publishing has sent a sample at or after it, each rig contributing its
// latest sample at or before the stamp (within max_age). Not thread-safe.
class Fuser {
 public:
  Fuser(const Room& room, FuserOptions options = {});

  // A sample of rig `rig` (its index in the room). Samples of one rig come in stamp order (an older one
  // is ignored and counted).
  void add(size_t rig, const RigSample& s);
  // The rig has stopped publishing (its writer is gone): fusion no longer waits for it.
  void end(size_t rig);
  // The fused poses that are complete now, in stamp order.
  std::vector<FusedPose> take_ready();
  // Everything held, as if every rig had ended (the end of a run).
  std::vector<FusedPose> flush();

  uint64_t out_of_order() const { return out_of_order_; }
  // Samples left out by the gate.
  uint64_t gated() const { return gated_; }
  // The weight of one sample alone (0 when it has no position).
  double weight(const RigSample& s) const;

 private:
  FusedPose fuse(int64_t stamp);
  std::vector<FusedPose> emit(bool all);

  Room room_;
  FuserOptions o_;
  struct RigState {
    std::vector<RigSample> held;  // in stamp order; the front is the latest one already used
    bool ended = false;
  };
  std::vector<RigState> rigs_;
  int64_t last_emitted_ = INT64_MIN;
  std::optional<FusedPose> last_valid_;  // the last fused pose with a position (the gate's centre)
  uint64_t out_of_order_ = 0;
  uint64_t gated_ = 0;
};

}  // namespace headtrack::room
