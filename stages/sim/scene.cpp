#include "sim/scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "io/frame_source.hpp"
#include "io/yaml.hpp"

namespace headtrack::sim {

namespace fs = std::filesystem;
using io::InputError;

cv::Vec3d sweet_spot(const RigConfig& rig) {
  return {rig.baseline_mm / 2.0, 0.0, 1540.0};
}

fs::path resolve_path(const std::string& spelling, const fs::path& base_dir, const fs::path& data_dir) {
  static const std::string kData = "$DATA/";
  if (spelling.rfind(kData, 0) == 0) {
    if (data_dir.empty()) {
      throw InputError(
          fmt::format("{}: the shared data folder is not known (set --data or HEADTRACK_DATA)", spelling));
    }
    return data_dir / spelling.substr(kData.size());
  }
  fs::path p(spelling);
  if (p.is_absolute() || base_dir.empty()) return p;
  return base_dir / p;
}

BackgroundConfig middlebury_background(const std::string& name, const fs::path& data_dir) {
  BackgroundConfig b;
  b.kind = BackgroundConfig::Kind::Stereo;
  const fs::path stereo = data_dir / "stereo";
  if (name == "cones" || name == "teddy" || name == "tsukuba" || name == "venus") {
    const fs::path d = stereo / "middlebury2001_2003" / name;
    b.left = d / "im2.png";
    b.right = d / "im6.png";
    b.disparity = d / "disp2.png";
    b.disparity_scale = name == "tsukuba" ? 16 : name == "venus" ? 8 : 4;  // datasets.xml
  } else if (name == "aloe") {
    const fs::path d = stereo / "middlebury2006_aloe";
    b.left = d / "aloeL.jpg";
    b.right = d / "aloeR.jpg";
    b.disparity = d / "aloeGT.png";
    b.disparity_scale = 1;
  } else if (name == "adirondack") {
    const fs::path d = stereo / "middlebury2014_adirondack";
    b.left = d / "Adirondack_left.png";
    b.right = d / "Adirondack_right.png";
    b.disparity = d / "Adirondack_gt.png";
    b.disparity_scale = 1;
  } else {
    throw InputError(
        fmt::format("unknown Middlebury pair '{}' (cones, teddy, tsukuba, venus, aloe, adirondack)", name));
  }
  b.describe = "middlebury:" + name;
  return b;
}

PersonConfig orl_person(int subject, int view, const fs::path& data_dir) {
  if (subject < 1 || subject > 40 || view < 1 || view > 10) {
    throw InputError(fmt::format("ORL face s{}/{}: subject must be 1..40 and view 1..10", subject, view));
  }
  PersonConfig p;
  p.kind = PersonConfig::Kind::Face;
  p.name = fmt::format("orl_s{}_{}", subject, view);
  p.image = data_dir / "faces" / "orl" / fmt::format("s{}", subject) / fmt::format("{}.pgm", view);
  // ORL images are 92x112 with the face roughly centred: this box runs from the eyebrows to the chin
  // and cheek to cheek on the 40 subjects.
  p.rect = cv::Rect(18, 28, 56, 64);
  return p;
}

PersonConfig video_person(const fs::path& data_dir, int start_frame) {
  PersonConfig p;
  p.kind = PersonConfig::Kind::Video;
  p.name = "franck";
  p.video = data_dir / "faces" / "video" / "franck.mp4";
  p.start_frame = start_frame;
  return p;
}

namespace {

// The draws of other people: a fixed generator with its own arithmetic, so the same seed gives the same
// people everywhere.
class PeopleDraw {
 public:
  explicit PeopleDraw(uint64_t seed) : state_(seed ^ 0x07e45ULL) {}

  double next() {  // [0, 1)
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
  }

  // An index into `count` items, 0..count-1.
  size_t pick(size_t count) { return static_cast<size_t>(next() * static_cast<double>(count)); }

  // A smooth sweep across the view at its own depth (1100 mm .. far_mm, then +-200 mm along the way),
  // some passing in front of the sweet spot, and a brightness of its own.
  void sweep_across(PersonConfig& p, const RigConfig& rig, double far_mm) {
    const cv::Vec3d sweet = sweet_spot(rig);
    const double z = 1100 + (far_mm - 1100) * next();
    const double half = std::tan(rig.hfov_deg * 3.14159265358979 / 360.0) * z;  // one camera's half view
    const double y = -150 + 300 * next();
    const bool left_to_right = next() < 0.5;
    const double xa = sweet[0] - half - 0.2 * half, xb = sweet[0] + half + 0.2 * half;
    p.trajectory.kind = TrajectoryConfig::Kind::Sweep;
    p.trajectory.from = {left_to_right ? xa : xb, y, z};
    p.trajectory.to = {left_to_right ? xb : xa, y + (-100 + 200 * next()), z + (-200 + 400 * next())};
    p.trajectory.period_s = 6 + 10 * next();
    p.gain = 0.8 + 0.4 * next();
  }

 private:
  uint64_t state_;
};

void check_far(double far_mm) {
  if (!(far_mm >= 1100 + 1))
    throw InputError(
        fmt::format("other people: the farthest depth {:.0f} mm must be beyond 1100 mm", far_mm));
}

}  // namespace

std::vector<PersonConfig> other_people(int count, uint64_t seed, const RigConfig& rig,
                                       const fs::path& data_dir, double far_mm) {
  if (count < 0 || count > 40)
    throw InputError(fmt::format("{} other people: must be 0..40 (ORL has 40 subjects)", count));
  check_far(far_mm);
  PeopleDraw draw(seed);
  std::vector<int> subjects;
  for (int s = 1; s <= 40; ++s) subjects.push_back(s);
  std::vector<PersonConfig> people;
  for (int i = 0; i < count; ++i) {
    const size_t pick = draw.pick(subjects.size());
    const int subject = subjects[pick];
    subjects.erase(subjects.begin() + static_cast<std::ptrdiff_t>(pick));
    PersonConfig p = orl_person(subject, 1 + static_cast<int>(draw.next() * 10), data_dir);
    draw.sweep_across(p, rig, far_mm);
    people.push_back(std::move(p));
  }
  return people;
}

std::vector<PersonConfig> other_people_from_faces(int count, uint64_t seed, const RigConfig& rig,
                                                  std::vector<PersonConfig> faces, double far_mm) {
  if (count < 0 || static_cast<size_t>(count) > faces.size()) {
    throw InputError(
        fmt::format("{} other people: must be 0..{} (one per face image given)", count, faces.size()));
  }
  check_far(far_mm);
  PeopleDraw draw(seed);
  std::vector<PersonConfig> people;
  for (int i = 0; i < count; ++i) {
    const size_t pick = draw.pick(faces.size());
    PersonConfig p = std::move(faces[pick]);
    faces.erase(faces.begin() + static_cast<std::ptrdiff_t>(pick));
    p.kind = PersonConfig::Kind::Face;
    draw.sweep_across(p, rig, far_mm);
    people.push_back(std::move(p));
  }
  return people;
}

namespace {

// Reading helpers that name the file and the key in every error.
class Reader {
 public:
  Reader(std::string file, fs::path base, fs::path data)
      : file_(std::move(file)), base_(std::move(base)), data_(std::move(data)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", file_, key, what));
  }

  void check_keys(const cv::FileNode& n, const std::string& where,
                  std::initializer_list<const char*> allowed) const {
    if (!n.isMap()) fail(where, "must be a map (key: value ...)");
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = (*it).name();
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) fail(where.empty() ? k : fmt::format("{}.{}", where, k), "unknown key");
    }
  }

  double number(const cv::FileNode& n, const std::string& key, double def) const {
    const cv::FileNode v = n[key];
    if (v.empty() || v.isNone()) return def;
    if (!v.isReal() && !v.isInt()) fail(key, "must be a number");
    return static_cast<double>(v);
  }
  int integer(const cv::FileNode& n, const std::string& key, int def) const {
    const cv::FileNode v = n[key];
    if (v.empty() || v.isNone()) return def;
    if (!v.isInt()) fail(key, "must be an integer");
    return static_cast<int>(v);
  }
  std::string text(const cv::FileNode& n, const std::string& key, const std::string& def) const {
    const cv::FileNode v = n[key];
    if (v.empty() || v.isNone()) return def;
    if (v.isString()) return static_cast<std::string>(v);
    if (v.isInt()) return std::to_string(static_cast<int>(v));
    fail(key, "must be a string");
  }
  fs::path path(const cv::FileNode& n, const std::string& key) const {
    const std::string s = text(n, key, "");
    if (s.empty()) return {};
    try {
      return resolve_path(s, base_, data_);
    } catch (const InputError& e) {
      fail(key, e.what());
    }
  }
  std::optional<cv::Vec3d> vec3(const cv::FileNode& n, const std::string& key) const {
    const cv::FileNode v = n[key];
    if (v.empty() || v.isNone()) return std::nullopt;
    if (!v.isSeq() || v.size() != 3) fail(key, "must be [x, y, z]");
    cv::Vec3d r;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].isReal() && !v[i].isInt()) fail(key, "must be [x, y, z] numbers");
      r[i] = static_cast<double>(v[i]);
    }
    return r;
  }
  std::optional<cv::Rect> rect(const cv::FileNode& n, const std::string& key) const {
    const cv::FileNode v = n[key];
    if (v.empty() || v.isNone()) return std::nullopt;
    if (!v.isSeq() || v.size() != 4) fail(key, "must be [x, y, w, h]");
    int r[4];
    for (int i = 0; i < 4; ++i) {
      if (!v[i].isInt()) fail(key, "must be [x, y, w, h] integers");
      r[i] = static_cast<int>(v[i]);
    }
    if (r[2] <= 0 || r[3] <= 0) fail(key, "width and height must be positive");
    return cv::Rect(r[0], r[1], r[2], r[3]);
  }
  const fs::path& data() const { return data_; }

 private:
  std::string file_;
  fs::path base_, data_;
};

TrajectoryConfig read_trajectory(const Reader& r, const cv::FileNode& n, const std::string& where) {
  TrajectoryConfig t;
  if (n.empty() || n.isNone()) return t;
  r.check_keys(n, where,
               {"type", "at", "center", "axis", "step_mm", "range_mm", "frames_per_step", "from", "to",
                "period_s", "amplitude_mm", "file"});
  const std::string type = r.text(n, "type", "static");
  using K = TrajectoryConfig::Kind;
  if (type == "static") {
    t.kind = K::Static;
    t.center = r.vec3(n, "at");
    if (!t.center) t.center = r.vec3(n, "center");
  } else if (type == "ruler") {
    t.kind = K::Ruler;
  } else if (type == "sweep") {
    t.kind = K::Sweep;
  } else if (type == "exit") {
    t.kind = K::Exit;
  } else if (type == "csv") {
    t.kind = K::Csv;
  } else if (type == "training") {
    t.kind = K::Training;
  } else {
    r.fail(where + ".type", "'" + type + "' is not one of static, ruler, sweep, exit, csv, training");
  }
  if (t.kind != K::Static) t.center = r.vec3(n, "center");
  const std::string axis = r.text(n, "axis", "x");
  if (axis == "x" || axis == "y" || axis == "z") {
    t.axis = axis[0];
  } else if (axis == "xyz" && t.kind == K::Ruler) {
    t.axis = 'a';
  } else {
    r.fail(where + ".axis", "must be x, y, z (or xyz for a ruler)");
  }
  if (t.kind == K::Exit && t.axis == 'z') r.fail(where + ".axis", "an exit trajectory leaves along x or y");
  t.step_mm = r.number(n, "step_mm", t.step_mm);
  t.range_mm = r.number(n, "range_mm", t.range_mm);
  t.frames_per_step = r.integer(n, "frames_per_step", 0);
  t.period_s = r.number(n, "period_s", t.period_s);
  t.amplitude_mm = r.number(n, "amplitude_mm", 0);
  if (t.kind == K::Sweep) {
    const auto from = r.vec3(n, "from");
    const auto to = r.vec3(n, "to");
    if (!from || !to) r.fail(where, "a sweep needs from: [x, y, z] and to: [x, y, z]");
    t.from = *from;
    t.to = *to;
  }
  if (t.kind == K::Csv) {
    t.csv = r.path(n, "file");
    if (t.csv.empty()) r.fail(where + ".file", "a csv trajectory needs file: FILE");
  }
  if (t.step_mm <= 0) r.fail(where + ".step_mm", "must be positive");
  if (t.period_s <= 0) r.fail(where + ".period_s", "must be positive");
  if (t.range_mm < 0 || t.frames_per_step < 0)
    r.fail(where, "range_mm and frames_per_step must not be negative");
  return t;
}

PersonConfig read_person(const Reader& r, const cv::FileNode& n, int index) {
  const std::string where = fmt::format("people[{}]", index);
  r.check_keys(n, where,
               {"name", "type", "image", "rect", "face_width_mm", "mask_scale", "mask_soft", "gain",
                "subject", "view", "video", "start_frame", "video_rate", "head_width_mm", "key_low",
                "key_high", "ref_right", "ref_below_top", "trajectory"});
  const std::string type = r.text(n, "type", "face");
  PersonConfig p;
  if (type == "face") {
    p.image = r.path(n, "image");
    if (p.image.empty()) r.fail(where + ".image", "a face person needs image: FILE");
  } else if (type == "orl") {
    if (r.data().empty())
      r.fail(where, "an ORL face needs the shared data folder (--data or HEADTRACK_DATA)");
    try {
      p = orl_person(r.integer(n, "subject", 1), r.integer(n, "view", 1), r.data());
    } catch (const InputError& e) {
      r.fail(where, e.what());
    }
  } else if (type == "video") {
    p.kind = PersonConfig::Kind::Video;
    p.video = r.path(n, "video");
    if (p.video.empty()) {
      if (r.data().empty())
        r.fail(where + ".video", "no video given and the shared data folder is not known");
      p = video_person(r.data(), 0);
    }
  } else {
    r.fail(where + ".type", "'" + type + "' is not one of face, orl, video");
  }
  p.name = r.text(n, "name", p.name.empty() ? fmt::format("person{}", index + 1) : p.name);
  if (auto rc = r.rect(n, "rect")) p.rect = rc;
  p.face_width_mm = r.number(n, "face_width_mm", p.face_width_mm);
  p.mask_scale = r.number(n, "mask_scale", p.mask_scale);
  p.mask_soft = r.number(n, "mask_soft", p.mask_soft);
  p.gain = r.number(n, "gain", p.gain);
  p.start_frame = r.integer(n, "start_frame", p.start_frame);
  p.video_rate = r.number(n, "video_rate", p.video_rate);
  p.head_width_mm = r.number(n, "head_width_mm", p.head_width_mm);
  p.key_low = r.number(n, "key_low", p.key_low);
  p.key_high = r.number(n, "key_high", p.key_high);
  p.ref_right = r.number(n, "ref_right", p.ref_right);
  p.ref_below_top = r.number(n, "ref_below_top", p.ref_below_top);
  p.trajectory = read_trajectory(r, n["trajectory"], where + ".trajectory");
  return p;
}

BackgroundConfig read_background(const Reader& r, const cv::FileNode& n) {
  BackgroundConfig b;
  if (n.empty() || n.isNone()) return b;
  r.check_keys(n, "background",
               {"type", "gray", "gain", "image", "z_mm", "width_mm", "left", "right", "disparity",
                "disparity_scale", "crop", "name"});
  const std::string type = r.text(n, "type", "uniform");
  if (type == "uniform") {
    b.gray = r.number(n, "gray", b.gray);
    b.describe = fmt::format("uniform:{}", b.gray);
  } else if (type == "plane") {
    b.kind = BackgroundConfig::Kind::Plane;
    b.image = r.path(n, "image");
    if (b.image.empty()) r.fail("background.image", "a plane background needs image: FILE");
    b.z_mm = r.number(n, "z_mm", b.z_mm);
    b.width_mm = r.number(n, "width_mm", 0);
    b.describe = "plane:" + b.image.string();
  } else if (type == "stereo") {
    b.kind = BackgroundConfig::Kind::Stereo;
    b.left = r.path(n, "left");
    b.right = r.path(n, "right");
    b.disparity = r.path(n, "disparity");
    if (b.left.empty() || b.right.empty() || b.disparity.empty()) {
      r.fail("background", "a stereo background needs left, right and disparity files");
    }
    b.disparity_scale = r.number(n, "disparity_scale", 1);
    b.describe = "stereo:" + b.left.string();
  } else if (type == "middlebury") {
    if (r.data().empty()) r.fail("background", "a Middlebury background needs the shared data folder");
    try {
      b = middlebury_background(r.text(n, "name", "cones"), r.data());
    } catch (const InputError& e) {
      r.fail("background.name", e.what());
    }
  } else {
    r.fail("background.type", "'" + type + "' is not one of uniform, plane, stereo, middlebury");
  }
  b.gain = r.number(n, "gain", b.gain);
  b.crop = r.rect(n, "crop");
  return b;
}

}  // namespace

Scene load_scene(const fs::path& file, const fs::path& data_dir) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read the scene file", file.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  // cv::FileStorage wants the YAML directive on the first line; plain YAML files lack it.
  const std::string text = io::with_yaml_directive(ss.str());
  cv::FileStorage storage;
  try {
    storage.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("{}: not a valid YAML scene file ({})", file.string(), e.err));
  }
  if (!storage.isOpened()) throw InputError(fmt::format("{}: not a valid YAML scene file", file.string()));

  const Reader r(file.string(), file.parent_path(), data_dir);
  const cv::FileNode root = storage.root();
  if (!root.isMap()) r.fail("(top level)", "the scene file must be a map of keys");
  r.check_keys(root, "",
               {"frames", "seed", "rig", "background", "people", "sensor", "shading_target", "white_level"});

  Scene s;
  s.frames = r.integer(root, "frames", s.frames);
  s.seed = static_cast<uint64_t>(r.number(root, "seed", static_cast<double>(s.seed)));
  if (const cv::FileNode rig = root["rig"]; !rig.empty()) {
    r.check_keys(rig, "rig", {"width", "height", "baseline_mm", "hfov_deg", "fps"});
    s.rig.size.width = r.integer(rig, "width", s.rig.size.width);
    s.rig.size.height = r.integer(rig, "height", s.rig.size.height);
    s.rig.baseline_mm = r.number(rig, "baseline_mm", s.rig.baseline_mm);
    s.rig.hfov_deg = r.number(rig, "hfov_deg", s.rig.hfov_deg);
    s.rig.fps = r.number(rig, "fps", s.rig.fps);
  }
  s.background = read_background(r, root["background"]);
  if (const cv::FileNode people = root["people"]; !people.empty() && !people.isNone()) {
    if (!people.isSeq()) r.fail("people", "must be a list (- type: ...)");
    for (int i = 0; i < static_cast<int>(people.size()); ++i)
      s.people.push_back(read_person(r, people[i], i));
  }
  if (const cv::FileNode sn = root["sensor"]; !sn.empty()) {
    r.check_keys(sn, "sensor",
                 {"vignetting", "gain_sigma", "offset", "offset_sigma", "noise_sigma", "exposure_left",
                  "exposure_right", "shutter_ms", "left", "right"});
    s.sensor.vignetting = r.number(sn, "vignetting", 0);
    s.sensor.gain_sigma = r.number(sn, "gain_sigma", 0);
    s.sensor.offset = r.number(sn, "offset", 0);
    s.sensor.offset_sigma = r.number(sn, "offset_sigma", 0);
    s.sensor.noise_sigma = r.number(sn, "noise_sigma", 0);
    s.sensor.exposure = {r.number(sn, "exposure_left", 1), r.number(sn, "exposure_right", 1)};
    s.sensor.shutter_ms = r.number(sn, "shutter_ms", 0);
    for (int cam = 0; cam < 2; ++cam) {
      const char* side = cam == 0 ? "left" : "right";
      const cv::FileNode cn = sn[side];
      if (cn.empty() || cn.isNone()) continue;
      const std::string where = std::string("sensor.") + side;
      r.check_keys(cn, where,
                   {"vignetting", "gain_sigma", "offset", "offset_sigma", "noise_sigma", "exposure"});
      SensorConfig::Camera& c = s.sensor.per_camera[static_cast<size_t>(cam)];
      auto opt = [&](const char* key, std::optional<double>& v) {
        if (!cn[key].empty()) v = r.number(cn, key, 0);
      };
      opt("vignetting", c.vignetting);
      opt("gain_sigma", c.gain_sigma);
      opt("offset", c.offset);
      opt("offset_sigma", c.offset_sigma);
      opt("noise_sigma", c.noise_sigma);
      s.sensor.exposure[static_cast<size_t>(cam)] =
          r.number(cn, "exposure", s.sensor.exposure[static_cast<size_t>(cam)]);
    }
  }
  const std::string target = r.text(root, "shading_target", "none");
  if (target == "white") {
    s.shading_target = ShadingTarget::White;
  } else if (target == "black") {
    s.shading_target = ShadingTarget::Black;
  } else if (target != "none") {
    r.fail("shading_target", "must be none, white or black");
  }
  s.white_level = r.number(root, "white_level", s.white_level);
  validate(s, file.string());
  return s;
}

void validate(const Scene& s, const std::string& where) {
  auto fail = [&](const std::string& what) { throw InputError(fmt::format("{}: {}", where, what)); };
  if (s.rig.size.width < 16 || s.rig.size.height < 16 || s.rig.size.width > 8192 ||
      s.rig.size.height > 8192) {
    fail("rig size must be between 16 and 8192 pixels per side");
  }
  if (s.rig.baseline_mm <= 0) fail("rig.baseline_mm must be positive");
  if (s.rig.hfov_deg <= 1 || s.rig.hfov_deg >= 170) fail("rig.hfov_deg must be between 1 and 170 degrees");
  if (s.rig.fps <= 0) fail("rig.fps must be positive");
  if (s.frames < 1) fail("frames must be at least 1");
  if (s.white_level < 0 || s.white_level > 255) fail("white_level must be within 0..255");
  for (int cam = 0; cam < 2; ++cam) {
    const SensorConfig::Effective e = s.sensor.effective(cam);
    const std::string side = cam == 0 ? "left" : "right";
    if (e.vignetting < 0 || e.vignetting >= 1) fail("sensor vignetting (" + side + ") must be within [0, 1)");
    if (e.gain_sigma < 0 || e.offset_sigma < 0 || e.noise_sigma < 0 || e.offset < 0) {
      fail("sensor offsets, spreads and noise (" + side + ") must not be negative");
    }
    if (e.exposure <= 0) fail("sensor exposure (" + side + ") must be positive");
  }
  if (s.sensor.shutter_ms < 0) fail("sensor.shutter_ms must not be negative");
  if (s.sensor.shutter_ms * s.rig.fps > 1000.0) fail("sensor.shutter_ms is longer than a frame");
  if (s.background.kind == BackgroundConfig::Kind::Plane && s.background.z_mm <= 0)
    fail("background.z_mm must be positive");
  if (s.background.kind == BackgroundConfig::Kind::Stereo && s.background.disparity_scale <= 0) {
    fail("background.disparity_scale must be positive");
  }
  if (s.people.size() > 254) fail("at most 254 people (label maps are 8-bit)");
  for (size_t i = 0; i < s.people.size(); ++i) {
    const PersonConfig& p = s.people[i];
    const std::string who = fmt::format("people[{}] ({})", i, p.name);
    if (p.face_width_mm <= 0 || p.head_width_mm <= 0)
      fail(who + ": face_width_mm and head_width_mm must be positive");
    if (p.mask_scale <= 0 || p.mask_soft < 0 || p.mask_soft > 1)
      fail(who + ": mask_scale > 0 and mask_soft in [0, 1]");
    if (p.gain <= 0) fail(who + ": gain must be positive");
    if (p.video_rate < 0 || p.start_frame < 0)
      fail(who + ": start_frame and video_rate must not be negative");
    if (p.key_high <= p.key_low) fail(who + ": key_high must be above key_low");
  }
}

}  // namespace headtrack::sim
