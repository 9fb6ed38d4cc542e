// A user profile (DESIGN.md, "Interfaces"): a folder PROFILES/USER/ holding
//   profile.yml                  user, face size, rig, thresholds, when and from what it was trained
//   left_recognizer.png ... right_tracker.png   the three banks per camera as lossless grids of faces
//                                (net/bank_image.hpp) that a person can look at
//   bank1_left_recognizer.png ...                with several recognizer banks (`train --banks K`,
//                                version 2), those of banks 1 .. K-1 (bank 0 is the files above)
// Several users live side by side in one profiles folder (the thesis's "user database"). The
// background snapshot of the scene (thesis 5.2 (6)) belongs to the rig, not to a user: it lives in
// PROFILES/background/ (left.png, right.png, background.yml) and serves every user.
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "net/som_bank.hpp"

namespace headtrack::track {

// The recognizer, detector and tracker banks of one camera (thesis 5.2 (5), (8), (9)).
// Empty until trained or loaded.
struct CameraNets {
  net::SomBank recognizer{8, 8};
  net::SomBank detector{8, 8};
  net::SomBank tracker{8, 8};
};

// What a profile was trained for: a profile from another rig (image size, focal length, baseline)
// would put the face at the wrong size and is refused.
struct RigId {
  cv::Size image_size;
  double focal_px = 0;
  double baseline_mm = 0;
  // The same rig within rounding: sizes equal, focal and baseline within 0.5 %.
  bool matches(const RigId& other) const;
  std::string describe() const;
};

// Several recognizer banks per side (thesis 7.2; `train --banks K`): the profile's networks trained K
// times, each time from one part of the training session (how it was parted: BankSplit), so that a
// user whose looks change over the session (head turned left, centre, right; glasses on and off) has a
// recognizer for each. In recognition every bank of every side competes (the lowest SAD wins); the
// winning bank's detector and tracker then follow the face. Bank 0 is Profile::left/right.
enum class BankSplit : uint8_t {
  kNone,        // one bank from the whole session (today's profile)
  kTime,        // K consecutive stretches of the session, equal in frames
  kAppearance,  // K clusters of the face windows (k-means by SAD over both cameras' windows)
  kSessions,    // banks from several training sessions (`train --add`), each parted as it was trained
};
const char* to_string(BankSplit s);
// "time", "appearance" or "sessions"; std::invalid_argument on anything else.
BankSplit parse_bank_split(const std::string& text);

// The most recognizer banks a profile holds.
inline constexpr int kMaxBanks = 8;

struct ExtraBank {
  CameraNets left, right;
  int frames = 0;            // training frames (of both cameras) this bank was trained from
  std::string trained_from;  // the training recording
};

struct Profile {
  std::string user;
  cv::Size face;  // the trained face window w x h: the minimum face the tracker finds
  RigId rig;
  std::string trained_at;    // ISO 8601, UTC
  std::string trained_from;  // the training recording
  int training_frames = 0;
  cv::Point first_left, first_right;  // the first frame's face centres after the head tracker's refinement
  int corrections = 0;                // frames where the elliptical head tracker corrected the training net
  double training_seconds = 0;
  // Statistics of the training, for choosing thresholds: the recognizer's and the detector's
  // confidence (thesis percent) on the training vectors themselves, median and maximum.
  double recognizer_confidence_median = 0, recognizer_confidence_max = 0;
  double detector_confidence_median = 0, detector_confidence_max = 0;
  CameraNets left, right;  // bank 0
  // Banks 1 .. K-1 (empty: one bank, today's profile). bank0_frames: the frames bank 0 was trained from
  // (training_frames with one bank).
  std::vector<ExtraBank> extra_banks;
  BankSplit bank_split = BankSplit::kNone;
  int bank0_frames = 0;
  int bank_count() const { return 1 + static_cast<int>(extra_banks.size()); }
  // Bank b's networks of camera `left` (true) or right.
  const CameraNets& nets(int bank, bool left) const;
};

// User names are folder names: letters, digits, '-', '_' and '.', not starting with '.'.
bool valid_user_name(const std::string& user);

// Writes PROFILES/USER/ through a temporary folder renamed into place: an existing profile is replaced
// whole or not at all. Throws io::InputError naming the folder on failure.
// `extra` (may be empty) writes more files into the folder before it is renamed into place (e.g. the
// LAMSTAR models of `train --recognizer lamstar`), so that they too are replaced with it or not at all.
void save_profile(const std::filesystem::path& profiles, const Profile& profile,
                  const std::function<void(const std::filesystem::path& folder)>& extra = {});

// Loads PROFILES/USER/. Throws io::InputError naming the file on a missing or corrupt profile, on
// banks of another face size or count, and, when `rig` is given, on a profile from another rig.
Profile load_profile(const std::filesystem::path& profiles, const std::string& user,
                     const std::optional<RigId>& rig = std::nullopt);

// The background snapshot of the rig: left and right images (CV_8UC1, rectified, shading-corrected).
struct Background {
  cv::Mat left, right;
  std::string taken_at, taken_from;
  int frames = 0;
};
void save_background(const std::filesystem::path& profiles, const Background& background);
// Empty when PROFILES/background/ does not exist; io::InputError when it exists but is corrupt or of
// another image size.
std::optional<Background> load_background(const std::filesystem::path& profiles, cv::Size image_size);

}  // namespace headtrack::track
