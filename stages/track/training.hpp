// Training a user (thesis 5.2.1, 5.2.2): from a recording of the user moving slowly through head poses
// and an ellipse on the first frame, per camera: the training collector gathers one face vector per
// frame (incremental training net + elliptical head tracker), then the recognizer (pairwise averages,
// 256), the detector (64) and the tracker (8) (Kohonen SOM) are trained from them.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/frame_source.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "train/training_collector.hpp"

namespace headtrack::track {

struct Ellipse {
  cv::Point centre;
  cv::Size size;  // the face window w x h
};

// "cx,cy,w,h" (integers, w and h at least 8). std::invalid_argument on anything else.
Ellipse parse_ellipse(const std::string& text);

struct TrainOptions {
  std::string user;
  Ellipse left;
  std::optional<Ellipse> right;  // found by stereo matching of the left window when absent
  int frames = 512;
  uint64_t seed = 1;
  // Recognizer banks per camera (thesis 7.2, profile.hpp "Several recognizer banks"): 1 is one set of
  // networks from the whole session (the thesis's profile); K > 1 parts the session by `bank_split`.
  int banks = 1;
  BankSplit bank_split = BankSplit::kTime;
  // Called after each training frame with its level-0 images (rectified, corrected) and where the
  // collectors took that frame's face windows (e.g. for another recognizer's training); may be empty.
  std::function<void(const cv::Mat& left, const cv::Mat& right, cv::Point left_centre,
                     cv::Point right_centre)>
      on_frame;
};

// Called after each training frame, and once per bank trained (frame = frames).
using TrainProgress = std::function<void(int frame, int frames, const char* what)>;

// Reads up to options.frames frames (fewer is an error: the thesis trains on 512) through the rig's
// front ends and trains both cameras. Throws io::InputError on a short or unreadable recording, and
// std::invalid_argument on an ellipse that does not fit the image or a right ellipse that cannot be
// found by stereo matching.
Profile train_user(io::FrameSource& source, Rig& rig, const TrainOptions& options,
                   const TrainProgress& progress = {}, const kernels::Table& kernels = kernels::active());

// The two phases of train_user, apart so that bench/bench_training can time each.
// Phase 1: the collection. Reads options.frames frames through the rig's front ends and follows the
// face in both cameras (same errors as train_user).
struct CollectedTraining {
  std::optional<train::TrainingCollector> left, right;  // both set once a frame was read
  int frames = 0;
};
CollectedTraining collect_training(io::FrameSource& source, Rig& rig, const TrainOptions& options,
                                   const TrainProgress& progress = {},
                                   const kernels::Table& kernels = kernels::active());

// Phase 2, per camera: the recognizer (pairwise averages), then the detector and the tracker (Kohonen
// SOM, seeds `seed` and `seed + 1`). `after_recognizer` (may be empty) runs between the two.
inline constexpr size_t kDetectorVectors = 64;
inline constexpr size_t kTrackerVectors = 8;
CameraNets train_camera_nets(const net::SomBank& training, uint64_t seed, const kernels::Table& kernels,
                             const std::function<void()>& after_recognizer = {});

// Several recognizer banks. Each bank needs at least kMinBankFrames training frames (the detector's 64
// vectors are trained from them).
inline constexpr int kMinBankFrames = 64;
// Which training frames (indices into the training sets, the two cameras' frames paired by index) each
// of up to `banks` banks is trained from, each in recording order:
//   kTime: `banks` consecutive stretches, equal within one frame;
//   kAppearance: k-means of the frames by the SAD of both cameras' face windows to the cluster means,
//     started from the time stretches' means (deterministic); a cluster that ends under kMinBankFrames is
//     dissolved into the others, so fewer banks than asked may come back (never none).
// std::invalid_argument when banks < 1 or there are fewer than banks * kMinBankFrames frames (banks > 1).
std::vector<std::vector<size_t>> split_training(const net::SomBank& left, const net::SomBank& right,
                                                int banks, BankSplit split,
                                                const kernels::Table& kernels = kernels::active());

// The profile's networks from the two cameras' training sets: with banks == 1 exactly as train_user has
// always trained them (left seed, right seed + 2, the whole session), else one set of networks per part
// of split_training (bank k: seeds seed + 4k and seed + 4k + 2), bank 0 in profile.left/right and the
// rest in profile.extra_banks; the recognizer and detector confidence statistics from the best bank of
// each training vector. `progress` (may be empty) is told after each camera's banks.
// `train --add`: the banks of `session` (the same user's profile from another training session, of the
// same face window and rig) appended to `profile`'s as further banks (bank split kSessions); the
// training statistics become the worse of the two, the frame counts and seconds their sums, trained_at
// the session's. std::invalid_argument on another face size or rig, or more than kMaxBanks in all.
void add_banks(Profile& profile, const Profile& session);

void train_banks(Profile& profile, const net::SomBank& left, const net::SomBank& right, int banks,
                 BankSplit split, uint64_t seed, const kernels::Table& kernels = kernels::active(),
                 const std::function<void(const std::string& what)>& progress = {});

}  // namespace headtrack::track
