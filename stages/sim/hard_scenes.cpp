#include "sim/hard_scenes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "headtrack/kernels/ellipse.hpp"
#include "io/frame_source.hpp"
#include "sim/renderer.hpp"
#include "sim/rig.hpp"
#include "sim/sensor.hpp"

namespace headtrack::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The draws: splitmix64 with its own arithmetic, so a seed gives the same scene with any standard library.
class Draw {
 public:
  explicit Draw(uint64_t seed) : state_(mix_seed(seed, 0x4a2d5ce4eULL)) {}
  double unit() {
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  size_t pick(size_t n) { return std::min(n - 1, static_cast<size_t>(unit() * static_cast<double>(n))); }
  uint64_t bits() { return static_cast<uint64_t>(unit() * 0x1.0p53); }

 private:
  uint64_t state_;
};

int even(double v) {
  return std::max(8, static_cast<int>(std::lround(v / 2)) * 2);
}

// The sprite's face centre at `centre`, scaled by a and rolled by `roll` (radians, clockwise on screen).
cv::Matx23d placement(const Sprite& s, double a, double roll, cv::Point2d centre) {
  const double c = a * std::cos(roll), n = a * std::sin(roll);
  return {c, -n, centre.x - (c * s.ref.x - n * s.ref.y), n, c, centre.y - (n * s.ref.x + c * s.ref.y)};
}

void draw_sprite(const Sprite& s, double a, double roll, cv::Point2d centre, cv::Mat& radiance) {
  cv::Mat premul, alpha;
  antialias(s, a, premul, alpha);
  composite_layer(premul, alpha, placement(s, a, roll, centre), radiance, nullptr, 0);
}

// The sensor model of sensor.hpp on a region of the image: out = offset + gain * radiance + noise.
void sense_region(const Sensor& sensor, const cv::Mat& radiance, cv::Rect roi, uint64_t noise_seed,
                  cv::Mat& out) {
  cv::Mat v = radiance.mul(sensor.gain()(roi));
  v += sensor.offset()(roi);
  if (sensor.noise_sigma() > 0) {
    cv::Mat noise(v.size(), CV_32F);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, sensor.noise_sigma());
    v += noise;
  }
  v.convertTo(out, CV_8U);
}

struct Layer {
  const Sprite* sprite;
  double a, roll, z;
  std::array<cv::Point2d, 2> centre;
};

}  // namespace

size_t HardSceneMaker::vector_length(cv::Size window) {
  return kernels::span_pixels(kernels::ellipse_spans(window.width, window.height));
}

HardSceneMaker::HardSceneMaker(const FaceSets& sets, std::filesystem::path data, HardSceneOptions options)
    : sets_(sets), data_(std::move(data)), o_(options) {
  if (sets_.people.empty()) throw io::InputError("hard scenes: the face sets hold nobody");
  if (sets_.backgrounds.empty()) throw io::InputError("hard scenes: no backgrounds");
}

const Background& HardSceneMaker::background(const std::string& name, cv::Size size) {
  const auto key = std::make_pair(name, size.width);
  auto it = backgrounds_.find(key);
  if (it != backgrounds_.end()) return it->second;
  RigConfig rc;
  rc.size = size;
  return backgrounds_.emplace(key, render_background(middlebury_background(name, data_), Rig(rc)))
      .first->second;
}

HardScene HardSceneMaker::make(uint64_t seed, uint64_t frame, const HardSceneRequest& request) {
  // Two streams of draws: the run's (rig, user, window, background, sensor, training) from the seed alone,
  // the frame's (where everyone is) from the seed and the frame.
  Draw d(seed);
  Draw fd(mix_seed(
      seed, static_cast<uint64_t>(request.layout >= 0 ? request.layout : static_cast<int64_t>(frame)) + 1));
  HardScene s;
  s.seed = seed;
  s.frame_index = frame;
  const bool vga = d.unit() < (request.vga_share >= 0 ? request.vga_share : o_.vga_share);
  s.image = vga ? cv::Size(640, 480) : cv::Size(320, 240);
  RigConfig rc;
  rc.size = s.image;
  const Rig rig(rc);
  const size_t drawn = d.pick(sets_.people.size());
  if (request.identity >= static_cast<int>(sets_.people.size()))
    throw io::InputError(fmt::format("hard scenes: no identity {} (the face sets hold {})", request.identity,
                                     sets_.people.size()));
  const FaceIdentity& user =
      sets_.people[request.identity >= 0 ? static_cast<size_t>(request.identity) : drawn];
  s.set = user.set;
  s.identity = user.id;
  s.background = sets_.backgrounds[d.pick(sets_.backgrounds.size())];
  const Background& bg = background(s.background, s.image);

  // The trained window, from the first training view's face box.
  const Sprite& first = user.training.front();
  const double max_h =
      std::min<double>(vga ? o_.max_window_h_vga : o_.max_window_h_qvga, o_.max_upscale * user.source_height);
  const double window_h = d.uniform(o_.min_window_h, std::max<double>(o_.min_window_h, max_h));
  const double a_train = window_h / first.face_px.height;  // sprite pixels to image pixels at training
  s.window = {even(first.face_px.width * a_train * d.uniform(0.75, 1.05)), even(window_h)};
  // mm per sprite pixel: the face box of a face crop is its physical width.
  const double mm_per_px = first.mm_per_px;
  const auto depth = [&](double a) { return rig.focal_px() * mm_per_px / a; };
  const double z_train = depth(a_train);
  const cv::Vec3d sweet = sweet_spot(rc);
  s.train_depth_mm = z_train;
  s.home_mm = {sweet[0], sweet[1], z_train};

  // The sensor.
  SensorConfig& sc = s.sensor;
  sc.noise_sigma = d.uniform(0.5, 3);
  sc.vignetting = d.uniform(0, 0.3);
  sc.gain_sigma = d.uniform(0, 0.02);
  sc.offset = d.uniform(0, 6);
  sc.offset_sigma = d.uniform(0, 1);
  sc.exposure[0] = d.uniform(0.8, 1.15);
  sc.exposure[1] = sc.exposure[0] * d.uniform(0.85, 1.15);
  const uint64_t sensor_seed = d.bits();
  const double phase = d.uniform(0, 2 * kPi);
  const std::array<Sensor, 2> sensors{Sensor(sc, s.image, 0, sensor_seed),
                                      Sensor(sc, s.image, 1, sensor_seed)};

  // The user in the frame.
  s.scale = fd.unit() < 0.5 ? fd.uniform(0.97, 1.03) : fd.uniform(1.0, o_.max_scale);
  s.roll_deg = fd.uniform(-o_.max_roll_deg, o_.max_roll_deg);
  const Sprite& view = user.test[fd.pick(user.test.size())];
  std::vector<Layer> layers;
  {
    Layer u{&view, a_train * s.scale, s.roll_deg * kPi / 180, 0, {}};
    u.z = depth(u.a);
    const double disp = rig.disparity(u.z);
    // Where both cameras see the face box (rolled: its bounding box) whole, with 2 px to spare.
    const double c = std::abs(std::cos(u.roll)), n = std::abs(std::sin(u.roll));
    const double fw = s.window.width * s.scale, fh = s.window.height * s.scale;
    const double bw = c * fw + n * fh, bh = n * fw + c * fh;
    double x0 = bw / 2 + 2 + disp, x1 = s.image.width - bw / 2 - 2;
    const double y0 = bh / 2 + 2, y1 = s.image.height - bh / 2 - 2;
    if (x1 < x0) x0 = x1 = (x0 + x1) / 2;  // a face too near for both views: centred between them
    u.centre[0] = {fd.uniform(x0, x1), fd.uniform(y0, y1)};
    u.centre[1] = u.centre[0] - cv::Point2d(disp, 0);
    if (request.user_mm) {
      // The same draws were made above, so the rest of the layout does not depend on where the user is.
      const cv::Vec3d& p = *request.user_mm;
      if (!(p[2] > 0))
        throw io::InputError(fmt::format("hard scenes: the user's depth {} mm is not ahead", p[2]));
      u.z = p[2];
      u.a = rig.focal_px() * mm_per_px / u.z;
      s.scale = u.a / a_train;
      u.centre = {rig.project(p, 0), rig.project(p, 1)};
    }
    s.truth = u.centre;
    const double ubw = c * s.window.width * s.scale + n * s.window.height * s.scale;
    const double ubh = n * s.window.width * s.scale + c * s.window.height * s.scale;
    for (const cv::Point2d& q : u.centre) {
      s.user_whole = s.user_whole && q.x - ubw / 2 >= -0.5 && q.x + ubw / 2 <= s.image.width - 0.5 &&
                     q.y - ubh / 2 >= -0.5 && q.y + ubh / 2 <= s.image.height - 0.5;
    }
    layers.push_back(u);
  }
  // Other people.
  std::vector<const FaceIdentity*> others;
  for (const FaceIdentity& p : sets_.people)
    if (&p != &user) others.push_back(&p);
  const int max_others = request.max_others >= 0 ? request.max_others : o_.max_others;
  const int min_others = std::min(request.min_others, max_others);
  const int nothers =
      others.empty()
          ? 0
          : min_others + static_cast<int>(fd.pick(static_cast<size_t>(max_others - min_others) + 1));
  for (int k = 0; k < nothers; ++k) {
    const FaceIdentity& p = *others[fd.pick(others.size())];
    const Sprite& v = p.test[fd.pick(p.test.size())];
    Layer o{&v, 0, fd.uniform(-o_.max_roll_deg, o_.max_roll_deg) * kPi / 180, 0, {}};
    o.a = window_h * fd.uniform(0.8, 1.4) / v.face_px.height;
    o.z = rig.focal_px() * v.mm_per_px / o.a;
    const double disp = rig.disparity(o.z);
    const double fw = v.face_px.width * o.a, fh = v.face_px.height * o.a;
    bool placed = false;
    for (int attempt = 0; attempt < 20 && !placed; ++attempt) {
      const cv::Point2d c(fd.uniform(0, s.image.width + disp), fd.uniform(0, s.image.height));
      // Never over the user's face box in the left image (their heads may touch).
      const bool off_rows = std::abs(c.y - s.truth[0].y) > (fh + s.window.height * s.scale) / 2;
      placed = off_rows || (!request.others_off_rows &&
                            std::abs(c.x - s.truth[0].x) > (fw + s.window.width * s.scale) / 2);
      o.centre = {c, c - cv::Point2d(disp, 0)};
    }
    if (!placed) continue;
    layers.push_back(o);
    ++s.others;
  }
  std::sort(layers.begin(), layers.end(), [](const Layer& a, const Layer& b) { return a.z > b.z; });
  const cv::Rect whole(cv::Point(0, 0), s.image);
  for (int cam = 0; cam < 2; ++cam) {
    const auto c = static_cast<size_t>(cam);
    cv::Mat radiance = bg.radiance[c].clone();
    for (const Layer& l : layers) draw_sprite(*l.sprite, l.a, l.roll, l.centre[c], radiance);
    sense_region(sensors[c], radiance, whole, mix_seed(mix_seed(sensor_seed, 100 + c), frame), s.frame[c]);
    sense_region(sensors[c], bg.radiance[c], whole, mix_seed(mix_seed(sensor_seed, 200 + c), frame),
                 s.empty[c]);
  }
  if (!request.training) return s;

  // The training recording near the sweet spot.
  const std::vector<kernels::Span> spans = kernels::ellipse_spans(s.window.width, s.window.height);
  const size_t len = kernels::span_pixels(spans);
  const cv::Point2d home[2] = {rig.project({sweet[0], sweet[1], z_train}, 0),
                               rig.project({sweet[0], sweet[1], z_train}, 1)};
  const int n = o_.training_frames;
  // The region each training frame is drawn in: the window, its sway and the roll's reach around it.
  const int mx = s.window.width, my = s.window.height;
  for (int cam = 0; cam < 2; ++cam) {
    const auto c = static_cast<size_t>(cam);
    s.training[c].resize(len * static_cast<size_t>(n));
    uint8_t* out = s.training[c].data();
    cv::Mat radiance, sensed;
    for (int f = 0; f < n; ++f) {
      const double t = static_cast<double>(f) / n;
      const Sprite& tv =
          user.training[static_cast<size_t>(f) * user.training.size() / static_cast<size_t>(n)];
      const double a = a_train * (1 + 0.03 * std::sin(2 * kPi * 3.1 * t + phase));
      const double roll = o_.training_roll_deg * kPi / 180 * std::sin(2 * kPi * 1.5 * t);
      const cv::Point2d centre =
          home[c] + cv::Point2d(0.15 * s.window.width * std::sin(2 * kPi * 2.3 * t + phase),
                                0.10 * s.window.height * std::sin(2 * kPi * 1.7 * t));
      const cv::Point ic(static_cast<int>(std::lround(centre.x)), static_cast<int>(std::lround(centre.y)));
      const cv::Rect roi = cv::Rect(ic.x - mx, ic.y - my, 2 * mx + 1, 2 * my + 1) & whole;
      bg.radiance[c](roi).copyTo(radiance);
      draw_sprite(tv, a, roll, centre - cv::Point2d(roi.tl()), radiance);
      sense_region(sensors[c], radiance, roi,
                   mix_seed(mix_seed(sensor_seed, 1000 + static_cast<uint64_t>(f)), c), sensed);
      const cv::Point tl = ic - cv::Point(s.window.width / 2, s.window.height / 2) - roi.tl();
      for (const kernels::Span& sp : spans) {
        const uint8_t* row = sensed.ptr(tl.y + sp.y) + tl.x + sp.x;
        out = std::copy(row, row + sp.len, out);
      }
    }
  }
  return s;
}

}  // namespace headtrack::sim
