// `headtrack background`: the background snapshot of the rig (thesis 5.2 (6)), from frames with nobody
// in view, for the recognizer's background test.
#include <fmt/format.h>

#include "cli.hpp"
#include "input/open_input.hpp"
#include "io/frame_source.hpp"
#include "progress.hpp"
#include "track/background.hpp"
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
  auto source = input::open_input(a.input).source;
  track::Rig rig = track::open_rig(a.input, source->size(),
                                   a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib),
                                   a.shading.empty() ? std::nullopt : std::optional<fs::path>(a.shading));
  TerminalProgress progress;
  const track::Background bg = track::take_background(*source, rig, a.frames, [&](int done, int total) {
    progress.show(fmt::format("background: {}/{} frames", done, total));
  });
  track::save_background(a.profiles, bg);
  progress.show("background: done", true);
  fmt::print("background snapshot from {} frames of {}: {}\n", bg.frames, bg.taken_from,
             (fs::path(a.profiles) / "background").string());
}

void add_background_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("background",
                                 "Take the background snapshot of the rig from frames with nobody "
                                 "in view (the recognizer's background test, thesis 5.2 (6))");
  auto a = std::make_shared<BackgroundArgs>();
  cmd->add_option("--input", a->input, "Frames with nobody in view: " + input::input_spellings())->required();
  cmd->add_option("--profiles", a->profiles, "The profiles folder; the snapshot goes to PROFILES/background")
      ->required();
  cmd->add_option("--frames", a->frames, "Frames averaged")->default_val(32)->check(CLI::Range(1, 100000));
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->callback([a] { run_background(*a); });
}

const CommandRegistration kBackgroundRegistration{60, add_background_command};

}  // namespace
}  // namespace headtrack::app
