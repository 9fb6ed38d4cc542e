// Simulated recordings for the benchmarks that compare detectors and recognizers (bench_detectors,
// bench_recognizers): rendered once through stages/sim into a work folder and reused when they are
// already there (the folder is the cache; a recording is complete when its meta.yml exists, since the
// simulator renames it into place whole).
#pragma once

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "eval/truth.hpp"
#include "sim/scene.hpp"
#include "sim/simulation.hpp"
#include "track/training.hpp"

namespace headtrack::bench {

inline std::filesystem::path data_folder(const std::filesystem::path& fallback) {
  const char* env = std::getenv("HEADTRACK_DATA");
  return env != nullptr && *env != '\0' ? std::filesystem::path(env) : fallback;
}

inline bool has_shared_data(const std::filesystem::path& data) {
  return std::filesystem::exists(data / "SOURCES.md") && std::filesystem::exists(data / "faces" / "orl") &&
         std::filesystem::exists(data / "faces" / "video" / "franck.mp4");
}

// Renders `scene` into `dir` unless a recording is there already.
inline const std::filesystem::path& ensure_recording(const std::filesystem::path& dir,
                                                     const sim::Scene& scene, const char* who) {
  if (!std::filesystem::exists(dir / "meta.yml")) {
    std::fprintf(stderr, "%s: simulating %s (%d frames, not timed)\n", who, dir.string().c_str(),
                 scene.frames);
    sim::SimulationOptions so;
    so.out = dir;
    so.overwrite = true;
    sim::write_simulation(scene, so);
  }
  return dir;
}

// The target's face on the first frame (truth.csv), as the window `size` centred on it.
inline track::Ellipse first_face(const std::filesystem::path& recording, cv::Size size) {
  const eval::Truth t = eval::read_truth_csv(recording / "truth.csv");
  const eval::TruthRow* r = t.target(t.frames.begin()->first);
  return {{static_cast<int>(std::lround(r->left.x)), static_cast<int>(std::lround(r->left.y))}, size};
}

inline std::string load_average() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  return fmt::format("{:.2f}, {:.2f}, {:.2f}", a, b, c);
}

}  // namespace headtrack::bench
