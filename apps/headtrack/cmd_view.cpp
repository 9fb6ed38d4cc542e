// `headtrack view RECORDING [--poses FILE] [--truth]`: the live page over a recording (engine/view), to
// review a session or a failure: a frame slider and play/pause, the poses file's windows and trail, the
// simulator's truth.
#include <fmt/format.h>

#include <memory>

#include "cli.hpp"
#include "engine/view/recording_view.hpp"
#include "engine/view/server.hpp"
#include "view_page.hpp"

namespace headtrack::app {
namespace {

struct ViewArgs {
  std::string recording, poses, config, calib, shading, listen = "127.0.0.1:8080";
  bool truth = false;
};

void run_view(const ViewArgs& a) {
  engine::view::RecordingViewOptions o;
  o.recording = a.recording;
  if (!a.poses.empty()) o.poses = a.poses;
  o.truth = a.truth;
  if (!a.calib.empty()) o.calib = a.calib;
  if (!a.shading.empty()) o.shading = a.shading;
  if (!a.config.empty()) o.tracker = track::load_tracker_config(a.config);
  const engine::view::Address address = view_address(a.listen);
  engine::view::RecordingView backend(o);
  engine::view::Server server(address, backend);
  serve_until_interrupted(fmt::format("{} frames of {}", backend.frames(), a.recording), server.url());
}

void add_view_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "view",
      "Review a recording in the live page: a frame slider, play/pause, the poses and the truth drawn");
  auto a = std::make_shared<ViewArgs>();
  cmd->add_option("recording", a->recording, "The recording folder")->required();
  cmd->add_option("--poses", a->poses, "A poses file of headtrack track over this recording, drawn");
  cmd->add_flag("--truth", a->truth, "Draw the simulator's truth (truth.csv of the recording)");
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->add_option("--config", a->config, "Tracker thresholds (YAML), for the confidence bar");
  cmd->add_option("--listen", a->listen,
                  "Serve the page on [HOST:]PORT (127.0.0.1: this machine only; 0.0.0.0:PORT opens it to the "
                  "network)")
      ->capture_default_str();
  cmd->callback([a] { run_view(*a); });
}

const CommandRegistration kViewRegistration{78, add_view_command};

}  // namespace
}  // namespace headtrack::app
