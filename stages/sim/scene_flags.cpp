#include "sim/scene_flags.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "io/frame_source.hpp"
#include "io/limits.hpp"
#include "io/strict_number.hpp"

namespace headtrack::sim {

namespace fs = std::filesystem;

namespace {

using Error = io::InputError;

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
    const auto x = io::parse_real(part);
    if (!x)
      throw FlagError(fmt::format("{} {}: expected {} comma-separated finite numbers", flag, text, count));
    v.push_back(*x);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (v.size() != count)
    throw FlagError(fmt::format("{} {}: expected {} comma-separated numbers", flag, text, count));
  return v;
}

PersonConfig target_person(const std::string& spec, const fs::path& data) {
  if (spec == "video" || spec.rfind("video:", 0) == 0) {
    const int start =
        spec == "video" ? 0 : static_cast<int>(numbers(spec.substr(6), "--target video:", 1)[0]);
    PersonConfig p = video_person(need_data(data, "--target video"), start);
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
    PersonConfig p = orl_person(subject, view, need_data(data, "--target " + spec));
    p.name = "target";
    return p;
  }
  if (spec.rfind("image:", 0) == 0) {
    PersonConfig p;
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
  throw FlagError(fmt::format(
      "--target {}: expected video[:START], dummy, orl:S[/V], image:FILE[@x,y,w,h] or none", spec));
}

TrajectoryConfig trajectory(const std::string& spec, const std::optional<cv::Vec3d>& at,
                            const RigConfig& rig) {
  using K = TrajectoryConfig::Kind;
  TrajectoryConfig t;
  t.center = at;
  const cv::Vec3d c = at.value_or(sweet_spot(rig));
  auto axis_of = [&](const std::string& s) -> char {
    if (s == "x" || s == "y" || s == "z") return s[0];
    throw FlagError(fmt::format("--trajectory {}: the axis must be x, y or z", spec));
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
    if (t.axis == 'z') throw FlagError("--trajectory exit-z: a person leaves the view along x or y");
  } else if (spec.rfind("csv:", 0) == 0) {
    t.kind = K::Csv;
    t.csv = spec.substr(4);
  } else {
    throw FlagError(
        fmt::format("--trajectory {}: expected static, training, ruler-x|y|z|xyz, sweep-x|y|z, exit-x|y or "
                    "csv:FILE",
                    spec));
  }
  return t;
}

BackgroundConfig background(const std::string& spec, const fs::path& data) {
  BackgroundConfig b;
  if (spec == "uniform" || spec.rfind("uniform:", 0) == 0) {
    if (spec != "uniform") b.gray = numbers(spec.substr(8), "--background uniform:", 1)[0];
    b.describe = fmt::format("uniform:{}", b.gray);
    return b;
  }
  if (spec.rfind("middlebury:", 0) == 0)
    return middlebury_background(spec.substr(11), need_data(data, "--background " + spec));
  if (spec.rfind("plane:", 0) == 0) {
    b.kind = BackgroundConfig::Kind::Plane;
    std::string file = spec.substr(6);
    if (const size_t at = file.rfind('@'); at != std::string::npos) {
      b.z_mm = numbers(file.substr(at + 1), "--background plane:FILE@", 1)[0];
      file = file.substr(0, at);
    }
    b.image = file;
    b.describe = "plane:" + file;
    return b;
  }
  throw FlagError(
      fmt::format("--background {}: expected uniform[:GRAY], middlebury:NAME or plane:FILE[@Z_MM]", spec));
}

}  // namespace

Scene build_scene(const SceneFlags& o, const fs::path& data) {
  Scene s;
  if (!o.scene.empty()) {
    if (o.target || o.trajectory || o.at) {
      throw FlagError(
          "--target, --trajectory and --at describe the target without a scene file; with --scene, put the "
          "people in the file");
    }
    s = load_scene(o.scene, data);
  }
  if (o.frames) s.frames = *o.frames;
  if (o.seed) s.seed = *o.seed;
  if (o.size) {
    const size_t x = o.size->find('x');
    const auto w = x == std::string::npos ? std::nullopt : io::parse_integer(o.size->substr(0, x));
    const auto h = x == std::string::npos ? std::nullopt : io::parse_integer(o.size->substr(x + 1));
    if (!w || !h) throw FlagError("--size " + *o.size + ": expected WxH, two integers");
    io::check_frame_size(*w, *h, "--size " + *o.size);
    s.rig.size = {static_cast<int>(*w), static_cast<int>(*h)};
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
    s.shading_target = *o.shading_target == "white" ? ShadingTarget::White : ShadingTarget::Black;

  if (o.scene.empty() && s.shading_target == ShadingTarget::None) {
    const std::string spec = o.target.value_or("video");
    if (spec != "none") {
      PersonConfig p = target_person(spec, data);
      std::optional<cv::Vec3d> at;
      if (o.at) {
        const auto v = numbers(*o.at, "--at", 3);
        at = cv::Vec3d(v[0], v[1], v[2]);
      }
      p.trajectory = trajectory(o.trajectory.value_or("training"), at, s.rig);
      s.people.push_back(std::move(p));
    } else if (o.trajectory || o.at) {
      throw FlagError("--trajectory and --at need a target (not --target none)");
    }
  }
  if (o.others && *o.others > 0) {
    auto others = other_people(*o.others, s.seed, s.rig, need_data(data, "--others"));
    for (auto& p : others) s.people.push_back(std::move(p));
  }
  validate(s, o.scene.empty() ? std::string("simulate") : o.scene.string());
  return s;
}

}  // namespace headtrack::sim
