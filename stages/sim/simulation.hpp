// Writes a simulated scene as a recording (io/recording.hpp) with its ground truth:
//   left/, right/, meta.yml, timestamps.csv   the frames (RecordingWriter)
//   calib.yml                                 the rig (K1 = K2, D = 0, R = I, T = (-baseline, 0, 0) mm)
//   truth.csv                                 one row per frame and person (format: truth_csv_header())
//   labels/left/NNNNNN.png, labels/right/...  8-bit label maps: 0 background, k person k
//   background_disparity.png                  16-bit, left view, disparity * 16 (0 unknown), if known
//   scene.yml                                 the scene as rendered (for the record)
// Nothing appears at `out` until the whole recording is written; bad input throws before anything is
// written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "io/recording.hpp"
#include "sim/renderer.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

struct SimulationOptions {
  std::filesystem::path out;
  bool overwrite = false;
  io::FrameFormat frame_format = io::FrameFormat::kPng;       // how left/ and right/ are stored
  std::function<void(int64_t done, int64_t total)> progress;  // may be empty
};

void write_simulation(const Scene& scene, const SimulationOptions& options);

// The comment block and column row that open truth.csv; `notes`: one reference note per person.
// `background` (may be null) adds the depth of its nearest point.
std::string truth_csv_header(const Rig& rig, const std::vector<std::string>& names,
                             const std::vector<std::string>& notes, const Background* background = nullptr);
std::string truth_csv_row(const TruthRow& row);
// Reads truth.csv back (for evaluation): every row, in file order. Throws io::InputError naming the file
// and the line on anything malformed.
std::vector<TruthRow> read_truth_csv(const std::filesystem::path& file);

// The target's (person 1) face on the first frame of a simulated recording, spelled as
// `headtrack train --ellipse-left` takes it: "cx,cy,w,h", the centre rounded, the size rounded and made
// even. Throws io::InputError when the recording's truth.csv has no row of person 1.
std::string first_target_ellipse(const std::filesystem::path& recording);

// The scene as YAML in the scene-file format (paths absolute).
std::string scene_to_yaml(const Scene& scene);

}  // namespace headtrack::sim
