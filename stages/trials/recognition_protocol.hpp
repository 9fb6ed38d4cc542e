// The thesis's recognizer-only protocol (5.3.2) on the hard scenes of sim/hard_scenes.hpp: for each
// person, a profile trained on that person's training (the scene run's 512 vectors per camera: the
// recognizer, detector and tracker banks as `headtrack train` builds them from a collection), then a test
// run of `frames` frames on the same rig in which that person appears among `min_others`..`max_others`
// other people of the split (or alone), everyone somewhere else in every frame. The tracker runs in
// recognizer-only mode: every frame is recognized afresh over both cameras and every level (the thesis
// kept its prediction; recognizing the whole frame each time is the stricter test), with the background
// test against the empty rig. A lock is the tracker's located face; it is right when its centre is within
// half the user's face window (at the user's size in that frame) of the user's true centre in the tracked
// image, else it is a false positive (the wrong face or a non-face). The thesis's error: the share of
// runs with at least one false positive (6.6-16 % with others, 3.3 % alone, over 30 people).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sim/face_sets.hpp"
#include "sim/hard_scenes.hpp"
#include "track/tracker.hpp"

namespace headtrack::eval {

struct ProtocolOptions {
  int frames = 30;     // frames per person's test run
  int min_others = 3;  // others in view in each frame (0 and 0: alone)
  int max_others = 5;
  double vga_share = 0;  // the thesis's 320x240
  track::TrackerConfig tracker;
  uint64_t seed = 1;  // each person's run: seed mixed with the person's index
  // The profile's recognizer banks per camera (track/training.hpp train_banks; 1: the thesis's profile)
  // and how the training session is parted between them.
  int banks = 1;
  track::BankSplit bank_split = track::BankSplit::kTime;
};

struct PersonRun {
  std::string identity, set;
  cv::Size window;
  int frames = 0;
  int locks = 0;           // frames where the tracker located a face
  int right = 0;           // of those, on the user
  int wrong = 0;           // on someone or something else
  int first_lock = -1;     // the first frame locked on the user, -1 when never
  int banks = 1;           // the profile's recognizer banks (fewer than asked when clusters were small)
  double worst_wrong = 0;  // the best (lowest) recognizer confidence of a wrong lock, percent
  bool false_positive() const { return wrong > 0; }
};

struct ProtocolResult {
  std::vector<PersonRun> runs;
  int false_positive_runs() const;
  double error_percent() const;  // false_positive_runs / runs
  int frames() const;
  int locks_right() const;
};

// What a tracker of a hard scene's run needs (shared by the trials): the user's profile as `headtrack
// train` builds it from the scene's training (`banks` recognizer banks per camera, parted by `split`),
// the rig's disparity-to-depth matrix, and the empty rig as the background snapshot.
struct SceneUser {
  track::Profile profile;
  cv::Mat q;
  track::Background background;
};
SceneUser scene_user(const sim::HardScene& first, int banks, track::BankSplit split, uint64_t seed,
                     const kernels::Table& kernels = kernels::active());

// The scene request of one person's run: that identity, others in view in [min_others, max_others].
sim::HardSceneRequest person_request(int person, int min_others, int max_others, double vga_share);

// A located pose is on the user when its centre is within half the user's face window (at the user's size
// in that frame) of the user's true centre in the tracked image.
bool on_user(const sim::HardScene& scene, const track::Pose& pose);

// Runs the protocol for `people` (indices into sets.people; each its own run). Throws io::InputError
// when the face sets are empty or a background cannot be read.
ProtocolResult run_recognizer_protocol(const sim::FaceSets& sets, const std::filesystem::path& data,
                                       const std::vector<int>& people, const ProtocolOptions& options,
                                       const kernels::Table& kernels = kernels::active());

// The Markdown table: one row per face set and one for all (runs, runs with a false positive, error %,
// frames, locks on the user, wrong locks), then the runs with a false positive by name.
std::string protocol_table(const ProtocolResult& result);

}  // namespace headtrack::eval
