// How fast the tracker locks on a static user, and on a user coming back into view (issue 13 item 2), on
// the hard scenes of sim/hard_scenes.hpp: for each person, a profile trained on that person's training
// (as the recognizer-only protocol builds it, recognition_protocol.hpp), then the tracker of thesis
// chapter 5 as it runs (both cameras, three levels, the background test against the empty rig, the
// recognition threshold), on:
//
//   - the lock grid: the user's face held still at each position of
//       a fine grid: 1 mm steps over +-reach mm in x and y (a square) around several points at and near
//         the sweet spot (where the training recording stood, at the trained size; the same point nearer,
//         at 1.2x; points a quarter of the shared view in from its corners at 1x and 1.1x), the view,
//         roll and other people fixed around each point, so only the place moves;
//       a coarse grid: 10 cm steps in x, y and z over the shared view (both cameras see the face box
//         whole, rolled by up to 15 degrees, 2 px to spare) at the depths where the face is 1 to 1.44
//         times the trained size (farther, it is smaller than the trained window, the smallest face the
//         tracker finds), each position its own view, roll and others;
//     the tracker forgets everything before each position, then runs up to `max_frames` frames of it
//     (the same scene, fresh sensor noise each frame); a position is locked within N frames when one of
//     its first N frames is located on the user (within half the face window of the user's true centre);
//   - re-lock runs: the user stands at the sweet spot, walks sideways (left or right, alternately) out of
//     both cameras' views at `walk_mm` per frame, stays out `frames_out` frames, walks back and stands;
//     one other person in view, never on the user's rows. The delay is the frames from the first frame
//     in which the user is whole in both images again to the first frame located on the user (0: that
//     very frame; "within 2 frames" is a delay of at most 1).
//
// A position not locked within the goal's frames is diagnosed on its first frame (LockMiss): the user's
// best window by the exhaustive scan (scan/recognition_scan.hpp) near the user's true centre, at every
// level, against the tracker's own scan of that level, with the profile's recognizer.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sim/face_sets.hpp"
#include "track/tracker.hpp"

namespace headtrack::eval {

struct LockGridOptions {
  int fine_points = 4;        // points with a fine grid around them (the order above; at most 4)
  double fine_reach_mm = 10;  // the fine grid: +-reach in x and y
  double fine_step_mm = 1;
  double coarse_step_mm = 100;         // the coarse grid, x, y and z
  int coarse_depths = 0;               // the nearest depths of the coarse grid to run (0: all)
  int lock_frames = 2;                 // the goal: locked within this many frames
  int max_frames = 6;                  // frames run at a position before it counts as never locked
  int relock_runs = 2;                 // re-lock runs per person (exits alternately left and right)
  double walk_mm = 15;                 // the user's walk, mm per frame
  int frames_out = 5;                  // frames out of view
  int relock_wait = 12;                // frames after fully back before a re-lock counts as never
  int min_others = 0, max_others = 3;  // others in view at the grid's positions
  double vga_share = 0.4;              // as the hard scenes
  bool coarse = true, fine = true, relock = true;
  bool diagnose = true;  // the misses' scans (an exhaustive scan each: slow at 640x480)
  track::TrackerConfig tracker;
  uint64_t seed = 1;  // each person: seed mixed with the person's index
};

// Why a position was not locked within the goal's frames: on its first frame, the camera where the user's
// best window (the exhaustive scan near the user's true centre, every level) matches best.
enum class LockMiss : uint8_t {
  kRejected,    // the tracker's scan found that window, under the threshold: the lock was refused
                // (the background test, or a better window of another level refused)
  kSearch,      // under the threshold, but the scan at that level ended elsewhere, on a worse window
  kRecognizer,  // under the threshold, but another window of that level scores better (and was refused)
  kThreshold,   // the user's best window is over the recognition threshold
  kWrong,       // the tracker locked off the user (beside the face, on someone else, on the background)
};
const char* to_string(LockMiss m);

struct GridCount {
  int positions = 0;
  int within = 0;                  // locked within lock_frames frames
  int later = 0;                   // locked after that, within max_frames
  int never = 0;                   // not in max_frames
  int wrong = 0;                   // positions with a lock off the user
  std::map<LockMiss, int> misses;  // positions not locked within lock_frames, by cause
  void add(const GridCount& o);
};

struct RelockRun {
  bool locked_at_start = false;  // locked on the user while standing at the start
  int delay = -1;                // frames from fully back to the lock (-1: never within relock_wait)
  int wrong = 0;                 // frames located off the user
};

struct PersonLocks {
  std::string identity, set;
  cv::Size window, image;
  GridCount fine, coarse;
  std::vector<RelockRun> relock;
  std::vector<std::string> miss_lines;   // one per position not locked within the goal's frames
  std::vector<std::string> wrong_lines;  // one per position with a lock off the user (its first)
};

struct LockGridResult {
  LockGridOptions options;
  std::vector<PersonLocks> people;
};

// Runs the trials for `people` (indices into sets.people). Throws io::InputError when the face sets are
// empty or a background cannot be read.
LockGridResult run_lock_grid(const sim::FaceSets& sets, const std::filesystem::path& data,
                             const std::vector<int>& people, const LockGridOptions& options,
                             const kernels::Table& kernels = kernels::active());

// The Markdown tables: the grids by face set and image size (positions, locked within the goal's frames,
// later, never, wrong, the misses' causes), the re-lock runs by face set (delays), then the misses.
std::string lock_grid_tables(const LockGridResult& result, size_t max_miss_lines = 40);

}  // namespace headtrack::eval
