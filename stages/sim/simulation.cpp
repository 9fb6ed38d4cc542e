#include "sim/simulation.hpp"

#include <cmath>

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include "calib/stereo_calibration.hpp"
#include "eval/truth.hpp"
#include "io/atomic_file.hpp"
#include "io/recording.hpp"

namespace headtrack::sim {

namespace fs = std::filesystem;

std::string truth_csv_header(const Rig& rig, const std::vector<std::string>& names,
                             const std::vector<std::string>& notes, const Background* background) {
  std::string h;
  h += "# headtrack simulate: ground truth, one row per frame and person. Lines starting with # are "
       "comments.\n";
  h += fmt::format(
      "# rig: {}x{}, f = {:.6f} px, principal point ({:.1f}, {:.1f}), baseline {} mm, rectified "
      "(calib.yml)\n",
      rig.size().width, rig.size().height, rig.focal_px(), rig.cx(), rig.cy(), rig.baseline_mm());
  h += "# x_mm y_mm z_mm: the face centre in rig coordinates (left camera centre, x right, y down, z "
       "forward)\n";
  h += "# left_x left_y right_x right_y: its projection in each image, pixels, integer = pixel centre;\n";
  h += "#   left_y == right_y and disparity = left_x - right_x = baseline * f / z_mm exactly\n";
  h += "# face_w face_h: the face box in pixels (the same in both images)\n";
  h += "# visible_left/right: the centre is inside that image and its pixel is labelled this person "
       "(labels/);\n";
  h += "#   visible = both; fraction_left/right: share of the face box inside the image and labelled this "
       "person\n";
  if (background != nullptr) {
    if (const double nearest = nearest_depth_mm(*background, rig); nearest > 0) {
      h += fmt::format(
          "# background: nearest point at {:.0f} mm (people are drawn in front of it; "
          "background_disparity.png: left view, disparity * 16)\n",
          nearest);
    }
  }
  for (size_t i = 0; i < names.size(); ++i) {
    h += fmt::format("# person {} ({}): {}\n", i + 1, names[i], i < notes.size() ? notes[i] : "");
  }
  h +=
      "frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y,face_w,face_h,disparity,"
      "visible_left,visible_right,fraction_left,fraction_right\n";
  return h;
}

std::string truth_csv_row(const TruthRow& r) {
  return fmt::format(
      "{},{:.6f},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{},{},{:.4f},"
      "{:.4f}\n",
      r.frame, r.time_s, r.person, r.name, r.visible ? 1 : 0, r.position_mm[0], r.position_mm[1],
      r.position_mm[2], r.left.x, r.left.y, r.right.x, r.right.y, r.face_px.width, r.face_px.height,
      r.disparity, r.visible_left ? 1 : 0, r.visible_right ? 1 : 0, r.fraction_left, r.fraction_right);
}

std::vector<TruthRow> read_truth_csv(const fs::path& file) {
  // One reader of the format (eval/truth.hpp, strict), its rows in the simulator's shape.
  const eval::Truth truth = eval::read_truth_csv(file);
  std::vector<TruthRow> rows;
  for (const auto& [frame, persons] : truth.frames) {
    for (const eval::TruthRow& e : persons) {
      TruthRow r;
      r.frame = e.frame;
      r.time_s = e.time_s;
      r.person = e.person;
      r.name = e.name;
      r.visible = e.visible;
      r.position_mm = {e.position_mm.x, e.position_mm.y, e.position_mm.z};
      r.left = e.left;
      r.right = e.right;
      r.face_px = {e.face_w, e.face_h};
      r.disparity = e.disparity;
      r.visible_left = e.visible_left;
      r.visible_right = e.visible_right;
      r.fraction_left = e.fraction_left;
      r.fraction_right = e.fraction_right;
      rows.push_back(std::move(r));
    }
  }
  return rows;
}

namespace {

std::string vec(const cv::Vec3d& v) {
  return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]);
}
std::string quoted(const fs::path& p) {
  return "\"" + p.string() + "\"";
}

}  // namespace

std::string scene_to_yaml(const Scene& s) {
  std::string y = "%YAML:1.0\n";
  y += fmt::format("frames: {}\nseed: {}\n", s.frames, s.seed);
  y += fmt::format("rig: {{width: {}, height: {}, baseline_mm: {}, hfov_deg: {}, fps: {}}}\n",
                   s.rig.size.width, s.rig.size.height, s.rig.baseline_mm, s.rig.hfov_deg, s.rig.fps);
  const BackgroundConfig& b = s.background;
  switch (b.kind) {
    case BackgroundConfig::Kind::Uniform:
      y += fmt::format("background: {{type: uniform, gray: {}}}\n", b.gray);
      break;
    case BackgroundConfig::Kind::Plane:
      y += fmt::format("background: {{type: plane, image: {}, z_mm: {}, width_mm: {}, gain: {}}}\n",
                       quoted(b.image), b.z_mm, b.width_mm, b.gain);
      break;
    case BackgroundConfig::Kind::Stereo:
      y += fmt::format(
          "background: {{type: stereo, left: {}, right: {}, disparity: {}, disparity_scale: {}, gain: {}",
          quoted(b.left), quoted(b.right), quoted(b.disparity), b.disparity_scale, b.gain);
      if (b.crop)
        y += fmt::format(", crop: [{}, {}, {}, {}]", b.crop->x, b.crop->y, b.crop->width, b.crop->height);
      y += "}\n";
      break;
  }
  y += "people:\n";
  if (s.people.empty()) y.back() = ' ', y += "[]\n";
  for (const PersonConfig& p : s.people) {
    y += fmt::format("  - name: {}\n", p.name);
    if (p.kind == PersonConfig::Kind::Face) {
      y += fmt::format("    type: face\n    image: {}\n", quoted(p.image));
      if (p.rect)
        y += fmt::format("    rect: [{}, {}, {}, {}]\n", p.rect->x, p.rect->y, p.rect->width, p.rect->height);
      y += fmt::format("    face_width_mm: {}\n    mask_scale: {}\n    mask_soft: {}\n", p.face_width_mm,
                       p.mask_scale, p.mask_soft);
    } else {
      y += fmt::format(
          "    type: video\n    video: {}\n    start_frame: {}\n    video_rate: {}\n    head_width_mm: {}\n"
          "    key_low: {}\n    key_high: {}\n    ref_right: {}\n    ref_below_top: {}\n",
          quoted(p.video), p.start_frame, p.video_rate, p.head_width_mm, p.key_low, p.key_high, p.ref_right,
          p.ref_below_top);
    }
    y += fmt::format("    gain: {}\n", p.gain);
    const TrajectoryConfig& t = p.trajectory;
    static const char* kinds[] = {"static", "ruler", "sweep", "exit", "csv", "training"};
    y += fmt::format("    trajectory: {{type: {}", kinds[static_cast<int>(t.kind)]);
    if (t.center) y += ", center: " + vec(*t.center);
    if (t.kind == TrajectoryConfig::Kind::Ruler || t.kind == TrajectoryConfig::Kind::Exit) {
      y += fmt::format(", axis: {}", t.axis == 'a' ? std::string("xyz") : std::string(1, t.axis));
    }
    if (t.kind == TrajectoryConfig::Kind::Ruler) {
      y += fmt::format(", step_mm: {}, range_mm: {}, frames_per_step: {}", t.step_mm, t.range_mm,
                       t.frames_per_step);
    }
    if (t.kind == TrajectoryConfig::Kind::Sweep) y += ", from: " + vec(t.from) + ", to: " + vec(t.to);
    if (t.kind == TrajectoryConfig::Kind::Sweep || t.kind == TrajectoryConfig::Kind::Exit) {
      y += fmt::format(", period_s: {}", t.period_s);
    }
    if (t.kind == TrajectoryConfig::Kind::Exit) y += fmt::format(", amplitude_mm: {}", t.amplitude_mm);
    if (t.kind == TrajectoryConfig::Kind::Csv) y += ", file: " + quoted(t.csv);
    y += "}\n";
  }
  const SensorConfig& c = s.sensor;
  y += fmt::format(
      "sensor: {{vignetting: {}, gain_sigma: {}, offset: {}, offset_sigma: {}, noise_sigma: {}, "
      "exposure_left: {}, exposure_right: {}, shutter_ms: {}",
      c.vignetting, c.gain_sigma, c.offset, c.offset_sigma, c.noise_sigma, c.exposure[0], c.exposure[1],
      c.shutter_ms);
  for (size_t cam = 0; cam < 2; ++cam) {
    const SensorConfig::Camera& pc = c.per_camera[cam];
    std::string fields;
    auto add = [&](const char* key, const std::optional<double>& v) {
      if (v) fields += fmt::format("{}{}: {}", fields.empty() ? "" : ", ", key, *v);
    };
    add("vignetting", pc.vignetting);
    add("gain_sigma", pc.gain_sigma);
    add("offset", pc.offset);
    add("offset_sigma", pc.offset_sigma);
    add("noise_sigma", pc.noise_sigma);
    if (!fields.empty()) y += fmt::format(", {}: {{{}}}", cam == 0 ? "left" : "right", fields);
  }
  y += "}\n";
  y += fmt::format("shading_target: {}\nwhite_level: {}\n",
                   s.shading_target == ShadingTarget::White   ? "white"
                   : s.shading_target == ShadingTarget::Black ? "black"
                                                              : "none",
                   s.white_level);
  return y;
}

void write_simulation(const Scene& scene, const SimulationOptions& options) {
  // Everything that can fail on bad input (images, videos, CSV trajectories) fails here, before any
  // file is created.
  Renderer renderer(scene);
  const Rig& rig = renderer.rig();
  std::string source = fmt::format("simulate:seed={}", scene.seed);
  if (scene.shading_target != ShadingTarget::None) {
    source +=
        scene.shading_target == ShadingTarget::White ? ",shading-target=white" : ",shading-target=black";
  } else {
    source += fmt::format(",people={}", scene.people.size());
    if (!scene.background.describe.empty()) source += ",background=" + scene.background.describe;
  }
  io::RecordingWriter writer(options.out, rig.size(), rig.fps(), source, options.overwrite,
                             options.frame_format);
  const fs::path dir = writer.staging_dir();
  fs::create_directories(dir / "labels" / "left");
  fs::create_directories(dir / "labels" / "right");

  std::vector<std::string> names;
  for (const PersonConfig& p : renderer.scene().people) names.push_back(p.name);
  const bool with_people = scene.shading_target == ShadingTarget::None;
  std::string truth =
      truth_csv_header(rig, with_people ? names : std::vector<std::string>{}, renderer.reference_notes(),
                       with_people ? &renderer.background() : nullptr);

  RenderedFrame f;
  const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
  for (int64_t i = 0; i < scene.frames; ++i) {
    renderer.render(i, f);
    io::FrameInfo info;
    info.frame_id = i;
    info.left_timestamp_ns = info.right_timestamp_ns =
        static_cast<int64_t>(std::llround(static_cast<double>(i) * 1e9 / rig.fps()));
    writer.write(f.left, f.right, info);
    const std::string name = fmt::format("{:06d}.png", i);
    if (!cv::imwrite((dir / "labels" / "left" / name).string(), f.label_left, png) ||
        !cv::imwrite((dir / "labels" / "right" / name).string(), f.label_right, png)) {
      throw io::InputError(fmt::format("{}: cannot write the label maps", (dir / "labels").string()));
    }
    for (const TruthRow& r : f.truth) truth += truth_csv_row(r);
    if (options.progress) options.progress(i + 1, scene.frames);
  }
  auto write_text = [&](const fs::path& file, const std::string& text) {
    io::write_file_atomically(file, text);
  };
  write_text(dir / "truth.csv", truth);
  write_text(dir / "scene.yml", scene_to_yaml(scene));
  if (!renderer.background().disparity_left.empty()) {
    cv::Mat d16;
    renderer.background().disparity_left.convertTo(d16, CV_16U, 16.0);
    std::vector<uchar> bytes;
    if (!cv::imencode(".png", d16, bytes)) throw io::InputError("cannot encode background_disparity.png");
    write_text(dir / "background_disparity.png", std::string(bytes.begin(), bytes.end()));
  }
  calib::save_calibration(rig.calibration(), dir / "calib.yml");
  writer.finish();
}

std::string first_target_ellipse(const std::filesystem::path& recording) {
  const std::filesystem::path file = recording / "truth.csv";
  for (const TruthRow& r : read_truth_csv(file)) {
    if (r.person != 1) continue;
    const auto even = [](double v) { return std::to_string(static_cast<int>(std::lround(v)) & ~1); };
    return std::to_string(std::lround(r.left.x)) + "," + std::to_string(std::lround(r.left.y)) + "," +
           even(r.face_px.width) + "," + even(r.face_px.height);
  }
  throw io::InputError("'" + file.string() + "': no row of person 1 (the target)");
}

}  // namespace headtrack::sim
