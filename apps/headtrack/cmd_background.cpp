// `headtrack background`: the background snapshot of the rig (thesis 5.2 (6)), from frames with nobody
// in view, for the recognizer's background test.
#include <fmt/format.h>

#include <ctime>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "io/frame_source.hpp"
#include "progress.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

struct BackgroundArgs {
  std::string input, profiles, calib, shading;
  int frames = 32;
};

void run_background(const BackgroundArgs& a) {
  auto source = io::open_source(a.input);
  track::Rig rig = track::open_rig(a.input, source->size(),
                                   a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib),
                                   a.shading.empty() ? std::nullopt : std::optional<fs::path>(a.shading));
  cv::Mat raw_l, raw_r, sum_l, sum_r;
  io::FrameInfo info;
  track::ImagePyramid l, r;
  TerminalProgress progress;
  int n = 0;
  // The snapshot is the mean of the frames after the front end (corrected and rectified as tracking
  // sees them), which also averages the sensor noise away.
  for (; n < a.frames && source->read(raw_l, raw_r, info); ++n) {
    rig.left->process(raw_l, l);
    rig.right->process(raw_r, r);
    if (n == 0) {
      sum_l = cv::Mat::zeros(l.level[0].size(), CV_32F);
      sum_r = cv::Mat::zeros(r.level[0].size(), CV_32F);
    }
    cv::accumulate(l.level[0], sum_l);
    cv::accumulate(r.level[0], sum_r);
    progress.show(fmt::format("background: {}/{} frames", n + 1, a.frames));
  }
  if (n == 0) throw Error(a.input + ": no frames");
  track::Background bg;
  sum_l.convertTo(bg.left, CV_8U, 1.0 / n);
  sum_r.convertTo(bg.right, CV_8U, 1.0 / n);
  bg.frames = n;
  bg.taken_from = source->describe();
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  bg.taken_at = buf;
  track::save_background(a.profiles, bg);
  progress.show("background: done", true);
  fmt::print("background snapshot from {} frames of {}: {}\n", n, bg.taken_from,
             (fs::path(a.profiles) / "background").string());
}

void add_background_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("background",
                                 "Take the background snapshot of the rig from frames with nobody "
                                 "in view (the recognizer's background test, thesis 5.2 (6))");
  auto a = std::make_shared<BackgroundArgs>();
  cmd->add_option("--input", a->input, "Frames with nobody in view (any source)")->required();
  cmd->add_option("--profiles", a->profiles, "The profiles folder; the snapshot goes to PROFILES/background")
      ->required();
  cmd->add_option("--frames", a->frames, "Frames averaged")->default_val(32)->check(CLI::Range(1, 100000));
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->callback([a] { run_background(*a); });
}

const CommandRegistration kRegistration{60, add_background_command};

}  // namespace
}  // namespace headtrack::app
