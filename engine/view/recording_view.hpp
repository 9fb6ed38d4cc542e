// `headtrack view RECORDING [--poses FILE] [--truth]`: the live page over a recording, for reviewing a
// session or a failure: any frame on request (the slider; play/pause), through the rig's shading
// correction and rectification when the recording has a calibration (poses are in rectified pixels),
// with the poses file's windows and position trail drawn and, with the simulator's truth.csv, the
// target's true face windows and position.
#pragma once

#include <cstdint>
#include <filesystem>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "engine/view/scene.hpp"
#include "engine/view/server.hpp"
#include "eval/truth.hpp"
#include "io/recording.hpp"

namespace headtrack::engine::view {

struct RecordingViewOptions {
  std::filesystem::path recording;
  std::optional<std::filesystem::path> poses;  // a poses file of `headtrack track`
  bool truth = false;                          // draw truth.csv of the recording (must exist)
  std::optional<std::filesystem::path> calib, shading;
  track::TrackerConfig tracker;  // its thresholds, for the confidence bar
  double history_s = 3;
  int jpeg_quality = 90;
};

class RecordingView final : public Backend {
 public:
  // Opens and checks everything (io::InputError naming the file when the recording, the poses file, the
  // truth or the calibration is missing or malformed, or a pose's frame is outside the recording).
  explicit RecordingView(const RecordingViewOptions& options);
  ~RecordingView() override;

  int64_t frames() const { return meta_.frame_count; }

  std::string info_json() override;
  std::optional<std::string> state_json(int64_t frame) override;
  std::shared_ptr<const std::string> image(Side side, int64_t frame, ImageFormat format) override;
  std::optional<int64_t> wait_newer(int64_t, std::chrono::milliseconds) override { return std::nullopt; }

 private:
  struct Shown {  // a frame's images after the front end (empty where a file is missing or malformed)
    std::shared_ptr<const cv::Mat> left, right;
  };
  Shown shown(int64_t frame);

  RecordingViewOptions options_;
  io::RecordingMeta meta_;
  std::optional<track::Rig> rig_;
  std::string info_;
  std::vector<std::optional<track::Pose>> poses_;  // by frame
  std::optional<eval::Truth> truth_;

  std::mutex mutex_;  // the front ends' scratch and the cache
  std::map<int64_t, Shown> cache_;
  std::list<int64_t> order_;  // oldest first
};

}  // namespace headtrack::engine::view
