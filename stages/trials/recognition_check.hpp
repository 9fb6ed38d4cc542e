// The recognition scan against the exhaustive scan on a hard scene (sim/hard_scenes.hpp), as the
// tracker runs it: each camera's recognizer (the pairwise averages of its training vectors) over the
// three pyramid levels of its image. Shared by tests/scan and bench/bench_recognition, so the test and
// the report count the same way.
//
// Per camera image ("frame"): the scan's window is the lowest-SAD window of its three level scans (the
// lower level on ties), the exhaustive one likewise; a hit is the same level and within 1 px (each axis)
// at that level. The exhaustive best is "on target" when it is within w/10, h/10 (level-0 pixels, scaled
// to the level) of the user's true face centre.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "scan/recognition_scan.hpp"
#include "sim/hard_scenes.hpp"

namespace headtrack::eval {

inline constexpr int kCheckLevels = 3;

struct LevelCheck {
  scan::ScanResult scan, exhaustive;
  bool hit = false;  // within 1 px of the exhaustive best at this level
};

struct CameraCheck {
  std::array<LevelCheck, kCheckLevels> level;
  int scan_level = -1, exhaustive_level = -1;  // where each found its best
  bool hit = false;                            // same level and within 1 px
  bool on_target = false;                      // the exhaustive best is the user's face
  bool scan_on_target = false;                 // the scan's best is
  double scan_us = 0;                          // the scan's CPU time over the three levels (this thread)
};

struct SceneCheck {
  std::array<CameraCheck, 2> camera;
};

// Counts of many scenes' checks, by face set, by trained window height (36-49, 50-69, 70-100 px) and by
// image size,
// and the Markdown table of them.
class CheckTally {
 public:
  void add(const sim::HardScene& scene, const SceneCheck& check);
  struct Row {
    int frames = 0, hits = 0, on_target = 0, scan_on_target = 0;
    uint64_t scan_evaluations = 0, exhaustive_evaluations = 0;
    double scan_us = 0;
  };
  const Row& total() const { return total_; }
  // | group | frames | hit rate | ... | one row per set, one per size bucket, then all.
  std::string table() const;
  // One line per frame that missed: scene seed, set, identity, camera, both windows and confidences.
  const std::vector<std::string>& misses() const { return misses_; }

 private:
  std::map<std::string, Row> by_set_, by_size_, by_image_;
  Row total_;
  std::vector<std::string> misses_;
};

// The exhaustive scan's results of a scene: [camera][level].
using ExhaustiveResults = std::array<std::array<scan::ScanResult, kCheckLevels>, 2>;

class RecognitionCheck {
 public:
  explicit RecognitionCheck(const kernels::Table& kernels = kernels::active()) : kernels_(&kernels) {}

  // The exhaustive scans of the scene (the expensive part: a caller may keep them, e.g. to try several
  // scan parameters on the same scenes).
  ExhaustiveResults exhaustive(const sim::HardScene& scene);

  // The scan on the scene against `exhaustive` (null: only the scan runs, for timing; hit stays false).
  SceneCheck check(const sim::HardScene& scene, const scan::RecognitionParams& params,
                   const ExhaustiveResults* exhaustive);

 private:
  const kernels::Table* kernels_;
};

}  // namespace headtrack::eval
