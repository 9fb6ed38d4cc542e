// The simulator's ground truth (truth.csv of `headtrack simulate`, format: sim::truth_csv_header) and its
// label maps (labels/left|right/NNNNNN.png: 0 background, k person k), read back for `headtrack eval`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "track/tracker.hpp"

namespace headtrack::eval {

// The rig of truth.csv's "# rig:" comment line.
struct RigInfo {
  int width = 0, height = 0;
  double focal_px = 0, cx = 0, cy = 0, baseline_mm = 0;
};

// One row of truth.csv: one person in one frame.
struct TruthRow {
  int64_t frame = 0;
  double time_s = 0;
  int person = 0;  // 1 is the target user
  std::string name;
  bool visible = false;  // visible_left && visible_right
  cv::Point3d position_mm;
  cv::Point2d left, right;  // projection of the face centre in each image (integer = pixel centre)
  double face_w = 0, face_h = 0, disparity = 0;
  bool visible_left = false, visible_right = false;
  double fraction_left = 0, fraction_right = 0;
  int line = 0;  // line in truth.csv (for messages)
};

struct Truth {
  std::string file;  // for messages
  RigInfo rig;
  // Every frame of the recording that has rows, in order, with its rows (persons in file order).
  std::map<int64_t, std::vector<TruthRow>> frames;
  // The target's row of `frame`, or null if the target has none there.
  const TruthRow* target(int64_t frame) const { return person_row(frame, 1); }
  // Person `person`'s row of `frame`, or null.
  const TruthRow* person_row(int64_t frame, int person) const;
};

// Reads truth.csv; io::InputError naming the file and line on anything malformed (no "# rig:" line, a
// wrong column header, a bad number, a repeated frame/person pair, no row for person 1).
Truth read_truth_csv(const std::filesystem::path& path);
Truth parse_truth_csv(std::istream& in, const std::string& name);

// What a located pose lands on: the label at a pixel of one side's image.
class LabelLookup {
 public:
  virtual ~LabelLookup() = default;
  // The label at `pixel` of `side`'s image in `frame`: 0 background, k person k.
  virtual int label(int64_t frame, track::Side side, cv::Point pixel) = 0;
};

// labels/left/NNNNNN.png and labels/right/NNNNNN.png under `dir`, read as needed. Errors (a missing or
// undecodable map, a wrong size or type) are io::InputError naming the file.
class LabelMaps : public LabelLookup {
 public:
  LabelMaps(std::filesystem::path dir, cv::Size expected);
  int label(int64_t frame, track::Side side, cv::Point pixel) override;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  cv::Size size_;
  int64_t cached_frame_ = -1;
  track::Side cached_side_ = track::Side::kNone;
  cv::Mat cached_;
};

// A poses file of `headtrack track` with the line number of each pose (for messages).
struct PoseFile {
  std::string file;
  std::vector<track::Pose> poses;
  std::vector<int> lines;          // lines[i]: the line of poses[i]
  std::vector<std::string> users;  // the user column's names (a pose's `user` indexes them)
  int rows_per_frame = 1;          // several users at once (track --max-users N): N rows a frame
};

// Reads a poses file (track::read_pose_csv) and checks it against the truth: every frame id must be a
// frame of truth.csv and appear once, or (several users at once) in runs of the same length on
// consecutive lines in a file of several frames, naming each user at most once; io::InputError naming the
// poses file and line otherwise.
PoseFile read_poses_for(const std::filesystem::path& path, const Truth& truth);

}  // namespace headtrack::eval
