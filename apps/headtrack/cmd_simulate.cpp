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
#include "sim/scene.hpp"
#include "sim/simulation.hpp"

namespace headtrack::app {

namespace {

namespace fs = std::filesystem;

struct SimulateOptions {
  std::string out;
  std::string scene;
  std::string data;
  std::optional<int> frames;
  std::optional<uint64_t> seed;
  std::optional<std::string> size;
  std::optional<double> baseline, hfov, fps;
  std::optional<std::string> target;
  std::optional<std::string> trajectory;
  std::optional<std::string> at;
  std::optional<int> others;
  std::optional<std::string> background;
  std::optional<double> noise, vignetting, gain_sigma, offset, offset_sigma, exposure_left, exposure_right,
      shutter;
  std::optional<std::string> shading_target;
  std::optional<double> white_level;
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

fs::path need_data(const fs::path& data, const std::string& flag) {
  if (data.empty())
    throw Error(flag + " needs the shared data folder: give --data DIR or set HEADTRACK_DATA");
  return data;
}

std::vector<double> numbers(const std::string& text, const std::string& flag, size_t count) {
  std::vector<double> v;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t end = text.find(',', pos);
    const std::string part = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    char* stop = nullptr;
    const double x = std::strtod(part.c_str(), &stop);
    if (part.empty() || stop == part.c_str() || *stop != '\0') {
      throw Error(fmt::format("{} {}: expected {} comma-separated numbers", flag, text, count));
    }
    v.push_back(x);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (v.size() != count)
    throw Error(fmt::format("{} {}: expected {} comma-separated numbers", flag, text, count));
  return v;
}

sim::PersonConfig target_person(const std::string& spec, const fs::path& data) {
  if (spec == "video" || spec.rfind("video:", 0) == 0) {
    const int start =
        spec == "video" ? 0 : static_cast<int>(numbers(spec.substr(6), "--target video:", 1)[0]);
    sim::PersonConfig p = sim::video_person(need_data(data, "--target video"), start);
    p.name = "target";
    return p;
  }
  if (spec == "dummy" || spec.rfind("orl:", 0) == 0) {
    int subject = 1, view = 1;
    if (spec != "dummy") {
      const std::string sv = spec.substr(4);
      const size_t slash = sv.find('/');
      subject = static_cast<int>(numbers(sv.substr(0, slash), "--target orl:", 1)[0]);
      if (slash != std::string::npos)
        view = static_cast<int>(numbers(sv.substr(slash + 1), "--target orl:", 1)[0]);
    }
    sim::PersonConfig p = sim::orl_person(subject, view, need_data(data, "--target " + spec));
    p.name = "target";
    return p;
  }
  if (spec.rfind("image:", 0) == 0) {
    sim::PersonConfig p;
    p.name = "target";
    std::string file = spec.substr(6);
    // image:FILE or image:FILE@x,y,w,h
    if (const size_t at = file.rfind('@'); at != std::string::npos) {
      const auto r = numbers(file.substr(at + 1), "--target image:FILE@", 4);
      p.rect = cv::Rect(static_cast<int>(r[0]), static_cast<int>(r[1]), static_cast<int>(r[2]),
                        static_cast<int>(r[3]));
      file = file.substr(0, at);
    }
    p.image = file;
    return p;
  }
  throw Error(fmt::format(
      "--target {}: expected video[:START], dummy, orl:S[/V], image:FILE[@x,y,w,h] or none", spec));
}

sim::TrajectoryConfig trajectory(const std::string& spec, const std::optional<cv::Vec3d>& at,
                                 const sim::RigConfig& rig) {
  using K = sim::TrajectoryConfig::Kind;
  sim::TrajectoryConfig t;
  t.center = at;
  const cv::Vec3d c = at.value_or(sim::sweet_spot(rig));
  auto axis_of = [&](const std::string& s) -> char {
    if (s == "x" || s == "y" || s == "z") return s[0];
    throw Error(fmt::format("--trajectory {}: the axis must be x, y or z", spec));
  };
  if (spec == "static") {
    t.kind = K::Static;
  } else if (spec == "training") {
    t.kind = K::Training;
  } else if (spec.rfind("ruler-", 0) == 0) {
    t.kind = K::Ruler;
    t.axis = spec.substr(6) == "xyz" ? 'a' : axis_of(spec.substr(6));
  } else if (spec.rfind("sweep-", 0) == 0) {
    // Across the view along x (both cameras' views), +-250 mm in y, 1100..2100 mm in z.
    t.kind = K::Sweep;
    const char a = axis_of(spec.substr(6));
    const double amp = a == 'x' ? 300 : a == 'y' ? 250 : 500;
    const int i = a == 'x' ? 0 : a == 'y' ? 1 : 2;
    t.from = c;
    t.to = c;
    t.from[i] -= amp;
    t.to[i] += amp;
    t.period_s = 8;
  } else if (spec.rfind("exit-", 0) == 0) {
    t.kind = K::Exit;
    t.axis = axis_of(spec.substr(5));
    if (t.axis == 'z') throw Error("--trajectory exit-z: a person leaves the view along x or y");
  } else if (spec.rfind("csv:", 0) == 0) {
    t.kind = K::Csv;
    t.csv = spec.substr(4);
  } else {
    throw Error(
        fmt::format("--trajectory {}: expected static, training, ruler-x|y|z|xyz, sweep-x|y|z, exit-x|y or "
                    "csv:FILE",
                    spec));
  }
  return t;
}

sim::BackgroundConfig background(const std::string& spec, const fs::path& data) {
  sim::BackgroundConfig b;
  if (spec == "uniform" || spec.rfind("uniform:", 0) == 0) {
    if (spec != "uniform") b.gray = numbers(spec.substr(8), "--background uniform:", 1)[0];
    b.describe = fmt::format("uniform:{}", b.gray);
    return b;
  }
  if (spec.rfind("middlebury:", 0) == 0)
    return sim::middlebury_background(spec.substr(11), need_data(data, "--background " + spec));
  if (spec.rfind("plane:", 0) == 0) {
    b.kind = sim::BackgroundConfig::Kind::Plane;
    std::string file = spec.substr(6);
    if (const size_t at = file.rfind('@'); at != std::string::npos) {
      b.z_mm = numbers(file.substr(at + 1), "--background plane:FILE@", 1)[0];
      file = file.substr(0, at);
    }
    b.image = file;
    b.describe = "plane:" + file;
    return b;
  }
  throw Error(
      fmt::format("--background {}: expected uniform[:GRAY], middlebury:NAME or plane:FILE[@Z_MM]", spec));
}

sim::Scene build_scene(const SimulateOptions& o) {
  const fs::path data = data_folder(o);
  sim::Scene s;
  if (!o.scene.empty()) {
    if (o.target || o.trajectory || o.at) {
      throw Error(
          "--target, --trajectory and --at describe the target without a scene file; with --scene, put the "
          "people in the file");
    }
    s = sim::load_scene(o.scene, data);
  }
  if (o.frames) s.frames = *o.frames;
  if (o.seed) s.seed = *o.seed;
  if (o.size) {
    int w = 0, h = 0;
    char extra = 0;
    if (std::sscanf(o.size->c_str(), "%dx%d%c", &w, &h, &extra) != 2)
      throw Error("--size " + *o.size + ": expected WxH");
    s.rig.size = {w, h};
  }
  if (o.baseline) s.rig.baseline_mm = *o.baseline;
  if (o.hfov) s.rig.hfov_deg = *o.hfov;
  if (o.fps) s.rig.fps = *o.fps;
  if (o.background) s.background = background(*o.background, data);
  if (o.noise) s.sensor.noise_sigma = *o.noise;
  if (o.vignetting) s.sensor.vignetting = *o.vignetting;
  if (o.gain_sigma) s.sensor.gain_sigma = *o.gain_sigma;
  if (o.offset) s.sensor.offset = *o.offset;
  if (o.offset_sigma) s.sensor.offset_sigma = *o.offset_sigma;
  if (o.exposure_left) s.sensor.exposure[0] = *o.exposure_left;
  if (o.exposure_right) s.sensor.exposure[1] = *o.exposure_right;
  if (o.shutter) s.sensor.shutter_ms = *o.shutter;
  if (o.white_level) s.white_level = *o.white_level;
  if (o.shading_target)
    s.shading_target = *o.shading_target == "white" ? sim::ShadingTarget::White : sim::ShadingTarget::Black;

  if (o.scene.empty() && s.shading_target == sim::ShadingTarget::None) {
    const std::string spec = o.target.value_or("video");
    if (spec != "none") {
      sim::PersonConfig p = target_person(spec, data);
      std::optional<cv::Vec3d> at;
      if (o.at) {
        const auto v = numbers(*o.at, "--at", 3);
        at = cv::Vec3d(v[0], v[1], v[2]);
      }
      p.trajectory = trajectory(o.trajectory.value_or("training"), at, s.rig);
      s.people.push_back(std::move(p));
    } else if (o.trajectory || o.at) {
      throw Error("--trajectory and --at need a target (not --target none)");
    }
  }
  if (o.others && *o.others > 0) {
    auto others = sim::other_people(*o.others, s.seed, s.rig, need_data(data, "--others"));
    for (auto& p : others) s.people.push_back(std::move(p));
  }
  sim::validate(s, o.scene.empty() ? "simulate" : o.scene);
  return s;
}

class Progress {
 public:
  explicit Progress(int64_t total) : total_(total), on_(::isatty(STDERR_FILENO)) {}
  ~Progress() {
    if (on_ && drawn_) fmt::print(stderr, "\n");
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(int64_t done) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    drawn_ = true;
    fmt::print(stderr, "\rsimulate: {}/{} frames\x1b[K", done, total_);
    std::fflush(stderr);
  }

 private:
  int64_t total_;
  bool on_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

void run_simulate(const SimulateOptions& o) {
  sim::Scene scene;
  try {
    scene = build_scene(o);
  } catch (const io::InputError& e) {
    throw Error(e.what());
  }
  const auto start = std::chrono::steady_clock::now();
  Progress progress(scene.frames);
  sim::SimulationOptions so;
  so.out = o.out;
  so.overwrite = o.force;
  so.progress = [&](int64_t done, int64_t) { progress.update(done); };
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
  cmd->add_option("--scene", opts->scene, "Scene file (YAML); flags below override it")
      ->check(CLI::ExistingFile);
  cmd->add_option("--data", opts->data,
                  "Shared data folder for $DATA paths, faces, videos, Middlebury (default: "
                  "HEADTRACK_DATA, ../shared/data)");
  cmd->add_option("--frames", opts->frames, "Number of frames (default 512)")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opts->seed, "Seed of every random choice (default 1)");
  cmd->add_option("--size", opts->size, "Image size WxH (default 320x240)");
  cmd->add_option("--baseline", opts->baseline, "Baseline in mm (default 300)");
  cmd->add_option("--hfov", opts->hfov, "Horizontal field of view in degrees (default 34)");
  cmd->add_option("--fps", opts->fps, "Frame rate (default 30)");
  cmd->add_option(
      "--target", opts->target,
      "The target user (person 1): video[:START] (franck.mp4 from START), dummy (a still ORL face), "
      "orl:S[/V], image:FILE[@x,y,w,h], none (default video)");
  cmd->add_option(
      "--trajectory", opts->trajectory,
      "Target trajectory: training (default), static, ruler-x|y|z|xyz, sweep-x|y|z, exit-x|y, csv:FILE");
  cmd->add_option("--at", opts->at,
                  "Centre of the trajectory x,y,z in mm (default: the sweet spot, baseline/2,0,1540)");
  cmd->add_option("--others", opts->others,
                  "Add N other people (ORL faces) sweeping across the view at other depths")
      ->check(CLI::Range(0, 40));
  cmd->add_option(
      "--background", opts->background,
      "uniform[:GRAY] (default uniform:60), middlebury:cones|teddy|tsukuba|venus|aloe|adirondack, "
      "plane:FILE[@Z_MM]");
  cmd->add_option("--noise", opts->noise, "Temporal noise sigma (DN)");
  cmd->add_option("--vignetting", opts->vignetting, "Fraction of light lost in the corners (0..1)");
  cmd->add_option("--gain-sigma", opts->gain_sigma, "Per-pixel gain spread (relative)");
  cmd->add_option("--offset", opts->offset, "Mean dark offset (DN)");
  cmd->add_option("--offset-sigma", opts->offset_sigma, "Per-pixel offset spread (DN)");
  cmd->add_option("--exposure-left", opts->exposure_left, "Exposure factor of the left camera (default 1)");
  cmd->add_option("--exposure-right", opts->exposure_right,
                  "Exposure factor of the right camera (default 1)");
  cmd->add_option("--shutter", opts->shutter, "Shutter time in ms for motion blur (default 0: none)");
  cmd->add_option("--shading-target", opts->shading_target,
                  "white|black: render flat-field calibration frames through the sensor model (thesis 4.2.3)")
      ->check(CLI::IsMember({"white", "black"}));
  cmd->add_option("--white-level", opts->white_level, "Radiance of the white target, 0..255 (default 200)");
  cmd->add_flag("--force", opts->force, "Replace DIR if it is an existing recording");
  cmd->callback([opts] { run_simulate(*opts); });
}

const CommandRegistration kRegistration{20, add_simulate_command};

}  // namespace
}  // namespace headtrack::app
