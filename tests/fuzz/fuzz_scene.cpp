// A scene file for `headtrack simulate --scene` (paths in it are relative to the scratch folder, where
// a small face image lies), then "\n====\n", then a trajectory CSV (csv: trajectories) built into a
// trajectory over the scene's rig.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "sim/rig.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace headtrack;
  static const bool ready = [] {
    cv::imwrite((fuzz::scratch() / "f.png").string(), cv::Mat(20, 16, CV_8UC1, cv::Scalar(150)));
    return true;
  }();
  (void)ready;
  const auto [scene_text, csv] = fuzz::split2(data, size);
  const fs::path scene_file = fuzz::scratch() / "scene.yml";
  fuzz::write_text(scene_file, scene_text);
  try {
    sim::load_scene(scene_file, {});
  }
  HEADTRACK_FUZZ_ALLOWED()
  const fs::path csv_file = fuzz::scratch() / "t.csv";
  fuzz::write_text(csv_file, csv);
  try {
    sim::TrajectoryConfig t;
    t.kind = sim::TrajectoryConfig::Kind::Csv;
    t.csv = csv_file;
    const sim::Rig rig(sim::RigConfig{});
    const sim::Trajectory trajectory(t, rig, 10);
    for (int i = 0; i < 10; ++i) trajectory.at(i / 30.0);
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
