// `headtrack simulate --out DIR`: renders a stereo recording of a scene with exact ground truth
// (stages/sim). A scene comes from a YAML file (--scene, format in stages/sim/scene.hpp) or from flags
// for the common cases; flags given with --scene override the file.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "cli.hpp"
#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "progress.hpp"
#include "sim/scene.hpp"
#include "sim/scene_flags.hpp"
#include "sim/simulation.hpp"

namespace headtrack::app {

namespace {

namespace fs = std::filesystem;

struct SimulateOptions {
  std::string out;
  std::string scene;
  std::string data;
  sim::SceneFlags flags;  // the scene file is `scene`, checked to exist by the option
  std::string frame_format = "png";
  bool force = false;
};

fs::path data_folder(const SimulateOptions& o) {
  if (!o.data.empty()) {
    if (!fs::is_directory(o.data)) throw Error(fmt::format("--data {}: no such folder", o.data));
    return o.data;
  }
  if (const char* env = std::getenv("HEADTRACK_DATA"); env != nullptr && *env != '\0') return env;
  // The shared data folder beside the checkout, as the tests look for it.
  for (const char* p : {"../shared/data", "/work/shared/data"}) {
    if (fs::is_directory(p)) return fs::absolute(p);
  }
  return {};
}

void run_simulate(const SimulateOptions& o) {
  sim::Scene scene;
  try {
    sim::SceneFlags flags = o.flags;
    flags.scene = o.scene;
    scene = sim::build_scene(flags, data_folder(o));
  } catch (const sim::FlagError& e) {
    throw UsageError(e.what());
  } catch (const io::InputError& e) {
    throw Error(e.what());
  }
  const auto start = std::chrono::steady_clock::now();
  TerminalProgress progress;  // also where a Ctrl-C is seen: the half-written recording is removed
  sim::SimulationOptions so;
  so.out = o.out;
  so.overwrite = o.force;
  so.frame_format = *io::parse_frame_format(o.frame_format);  // checked by the option
  so.progress = [&](int64_t done, int64_t total) {
    progress.show(fmt::format("simulate: {}/{} frames", done, total), done == total);
  };
  sim::write_simulation(scene, so);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("wrote {}: {} frames {}x{}, {} people, in {:.2f} s\n", o.out, scene.frames, scene.rig.size.width,
             scene.rig.size.height,
             scene.shading_target == sim::ShadingTarget::None ? scene.people.size() : 0, secs);
}

void add_simulate_command(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate",
                                 "Render a stereo recording with exact ground truth (truth.csv, labels/)");
  cmd->footer(
      "Examples:\n"
      "  training recording of the target user (512 frames, thesis 5.2.1):\n"
      "    headtrack simulate --out train --target video --trajectory training\n"
      "  test recording, the target plus three other people, real stereo background:\n"
      "    headtrack simulate --out test --target video:600 --trajectory sweep-x --others 3 --background "
      "middlebury:cones\n"
      "  thesis static precision test with a dummy head (ruler steps every 10 cm):\n"
      "    headtrack simulate --out ruler --target dummy --trajectory ruler-xyz --frames 460\n"
      "  shading calibration frames of the same sensor model (thesis 4.2.3):\n"
      "    headtrack simulate --out white --shading-target white --vignetting 0.3 --noise 2 --seed 7\n"
      "Scene files: see the comment at the top of stages/sim/scene.hpp.");
  cmd->add_option("--out", opts->out, "Recording folder to write")->required();
  add_frame_format_option(*cmd, opts->frame_format);
  cmd->add_option("--scene", opts->scene, "Scene file (YAML); flags below override it")
      ->check(CLI::ExistingFile);
  cmd->add_option("--data", opts->data,
                  "Shared data folder for $DATA paths, faces, videos, Middlebury (default: "
                  "HEADTRACK_DATA, ../shared/data)");
  cmd->add_option("--frames", opts->flags.frames, "Number of frames (default 512)")->check(whole_at_least(1));
  cmd->add_option("--seed", opts->flags.seed, "Seed of every random choice (default 1)");
  cmd->add_option("--size", opts->flags.size, "Image size WxH (default 320x240)");
  cmd->add_option("--baseline", opts->flags.baseline, "Baseline in mm (default 300)");
  cmd->add_option("--hfov", opts->flags.hfov, "Horizontal field of view in degrees (default 34)");
  cmd->add_option("--fps", opts->flags.fps, "Frame rate (default 30)");
  cmd->add_option(
      "--target", opts->flags.target,
      "The target user (person 1): video[:START] (franck.mp4 from START), dummy (a still ORL face), "
      "orl:S[/V], image:FILE[@x,y,w,h], none (default video)");
  cmd->add_option(
      "--trajectory", opts->flags.trajectory,
      "Target trajectory: training (default), static, ruler-x|y|z|xyz, sweep-x|y|z, exit-x|y, csv:FILE");
  cmd->add_option("--at", opts->flags.at,
                  "Centre of the trajectory x,y,z in mm (default: the sweet spot, baseline/2,0,1540)");
  cmd->add_option("--others", opts->flags.others,
                  "Add N other people (ORL faces) sweeping across the view at other depths")
      ->check(CLI::Range(0, 40));
  cmd->add_option(
      "--background", opts->flags.background,
      "uniform[:GRAY] (default uniform:60), middlebury:cones|teddy|tsukuba|venus|aloe|adirondack, "
      "plane:FILE[@Z_MM]");
  cmd->add_option("--noise", opts->flags.noise, "Temporal noise sigma (DN)");
  cmd->add_option("--vignetting", opts->flags.vignetting, "Fraction of light lost in the corners (0..1)");
  cmd->add_option("--gain-sigma", opts->flags.gain_sigma, "Per-pixel gain spread (relative)");
  cmd->add_option("--offset", opts->flags.offset, "Mean dark offset (DN)");
  cmd->add_option("--offset-sigma", opts->flags.offset_sigma, "Per-pixel offset spread (DN)");
  cmd->add_option("--exposure-left", opts->flags.exposure_left,
                  "Exposure factor of the left camera (default 1)");
  cmd->add_option("--exposure-right", opts->flags.exposure_right,
                  "Exposure factor of the right camera (default 1)");
  cmd->add_option("--shutter", opts->flags.shutter, "Shutter time in ms for motion blur (default 0: none)");
  cmd->add_option("--shading-target", opts->flags.shading_target,
                  "white|black: render flat-field calibration frames through the sensor model (thesis 4.2.3)")
      ->check(CLI::IsMember({"white", "black"}));
  cmd->add_option("--white-level", opts->flags.white_level,
                  "Radiance of the white target, 0..255 (default 200)");
  cmd->add_flag("--force", opts->force, "Replace DIR if it is an existing recording");
  cmd->callback([opts] { run_simulate(*opts); });
}

const CommandRegistration kSimulateRegistration{20, add_simulate_command};

}  // namespace
}  // namespace headtrack::app
