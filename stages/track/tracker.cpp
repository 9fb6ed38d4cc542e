#include "track/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;

// --- Config file -----------------------------------------------------------------------------------

namespace {

struct Field {
  const char* name;
  double TrackerConfig::*d;
  int TrackerConfig::*i;
  bool TrackerConfig::*b;
  double lo, hi;
};

constexpr Field kFields[] = {
    {"recognition_threshold", &TrackerConfig::recognition_threshold, nullptr, nullptr, 0, 100},
    {"detection_threshold", &TrackerConfig::detection_threshold, nullptr, nullptr, 0, 100},
    {"background_test", nullptr, nullptr, &TrackerConfig::background_test, 0, 1},
    {"recognize_on_loss", nullptr, nullptr, &TrackerConfig::recognize_on_loss, 0, 1},
    {"min_depth_mm", &TrackerConfig::min_depth_mm, nullptr, nullptr, 50, 100000},
    {"max_depth_mm", &TrackerConfig::max_depth_mm, nullptr, nullptr, 50, 100000},
    {"disparity_margin", nullptr, &TrackerConfig::disparity_margin, nullptr, 1, 256},
    {"smoothing_window", nullptr, &TrackerConfig::smoothing_window, nullptr, 1,
     smoothing::MedianFilter::kMaxWindow},
};

}  // namespace

TrackerConfig load_tracker_config(const fs::path& file) {
  const std::string q = "'" + file.string() + "'";
  if (!fs::exists(file)) throw io::InputError(q + ": missing");
  cv::FileStorage in;
  try {
    in.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw io::InputError(q + ": not a valid YAML file");
  }
  if (!in.isOpened()) throw io::InputError(q + ": cannot be read");
  TrackerConfig c;
  std::set<std::string> known;
  for (const Field& f : kFields) known.insert(f.name);
  const cv::FileNode root = in.root();
  for (const auto& key : root.keys()) {
    if (!known.count(key)) throw io::InputError(q + ": unknown field '" + key + "'");
  }
  for (const Field& f : kFields) {
    const cv::FileNode n = root[f.name];
    if (n.empty()) continue;
    if (!n.isReal() && !n.isInt()) throw io::InputError(q + ": field '" + f.name + "' is not a number");
    const double v = n.real();
    if (!(v >= f.lo && v <= f.hi)) {
      throw io::InputError(q + ": field '" + f.name + "' = " + std::to_string(v) + " is outside [" +
                           std::to_string(f.lo) + ", " + std::to_string(f.hi) + "]");
    }
    if (f.d) c.*(f.d) = v;
    if (f.i) c.*(f.i) = static_cast<int>(v);
    if (f.b) c.*(f.b) = v != 0;
  }
  if (c.min_depth_mm >= c.max_depth_mm) throw io::InputError(q + ": min_depth_mm must be below max_depth_mm");
  return c;
}

void save_tracker_config(const TrackerConfig& c, const fs::path& file) {
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  for (const Field& f : kFields) {
    if (f.d) out << f.name << c.*(f.d);
    if (f.i) out << f.name << c.*(f.i);
    if (f.b) out << f.name << static_cast<int>(c.*(f.b));
  }
  io::write_file_atomically(file, out.releaseAndGetString());
}

// --- Tracker -----------------------------------------------------------------------------------------

struct Tracker::SideState {
  const CameraNets* nets = nullptr;
  std::vector<std::unique_ptr<scan::RecognitionScan>> scans;       // per level
  std::vector<std::unique_ptr<scan::BackgroundTest>> backgrounds;  // per level, empty without snapshot
  std::unique_ptr<scan::WindowSearch> search;
};

Tracker::Tracker(const Profile& profile, const TrackerConfig& config, const cv::Mat& q, cv::Size image,
                 const std::optional<Background>& background, const kernels::Table& kernels)
    : profile_(profile),
      config_(config),
      image_(image),
      kernels_(&kernels),
      left_(std::make_unique<SideState>()),
      right_(std::make_unique<SideState>()),
      matcher_(
          [&] {
            stereo::MatcherConfig m;
            // The largest face window: the trained face at the smallest level, scaled back to level 0.
            m.max_window_width = static_cast<int>(std::ceil(profile.face.width * 1.2 * 1.2)) + 4;
            m.max_window_height = static_cast<int>(std::ceil(profile.face.height * 1.2 * 1.2)) + 4;
            const stereo::Triangulator t(q);
            const double far = t.disparity_at_depth(config.max_depth_mm).value_or(0);
            const double near = t.disparity_at_depth(config.min_depth_mm).value_or(image.width - 1);
            m.min_disparity = std::max(0, static_cast<int>(std::floor(far)));
            m.max_disparity =
                std::clamp(static_cast<int>(std::ceil(near)), m.min_disparity + 2, image.width - 1);
            return m;
          }(),
          kernels),
      triangulator_(q),
      pyramid_(pyramid::PyramidConfig{image, 1.2, kLevels - 1}),
      smoother_(config.smoothing_window) {
  d_min_ = matcher_.config().min_disparity;
  d_max_ = matcher_.config().max_disparity;
  const pyramid::Pyramid& pyr = pyramid_;
  for (Side s : {Side::kLeft, Side::kRight}) {
    SideState& st = side(s);
    st.nets = s == Side::kLeft ? &profile.left : &profile.right;
    for (int l = 0; l < kLevels; ++l) {
      st.scans.push_back(std::make_unique<scan::RecognitionScan>(profile.face.width, profile.face.height,
                                                                 pyr.size(l), kernels));
    }
    st.search = std::make_unique<scan::WindowSearch>(profile.face.width, profile.face.height, kernels);
    if (background && config.background_test) {
      const cv::Mat& snap = s == Side::kLeft ? background->left : background->right;
      if (snap.size() != image) throw std::invalid_argument("tracker: background snapshot of another size");
      ImagePyramid bp;
      bp.level[0] = snap;
      std::array<cv::Mat, kLevels - 1> reduced;
      pyr.process(snap, std::span<cv::Mat>(reduced.data(), reduced.size()));
      for (int l = 1; l < kLevels; ++l) bp.level[l] = reduced[l - 1];
      for (int l = 0; l < kLevels; ++l) {
        st.backgrounds.push_back(std::make_unique<scan::BackgroundTest>(bp.level[l], profile.face.width,
                                                                        profile.face.height, kernels));
      }
    }
  }
}

Tracker::~Tracker() = default;

Tracker::SideState& Tracker::side(Side s) {
  return s == Side::kRight ? *right_ : *left_;
}

void Tracker::set_task_runner(TaskRunner run) {
  run_ = std::move(run);
}

void Tracker::recognize(const ImagePyramid& left, const ImagePyramid& right, SideCandidate& l,
                        SideCandidate& r) {
  scan::RecognitionParams params;
  params.threshold_percent = config_.recognition_threshold;
  const auto image = [&](int side, int level) -> const cv::Mat& {
    return (side == 0 ? left : right).level[static_cast<size_t>(level)];
  };
  std::array<scan::ScanResult, 2 * kLevels> results{};
  const auto task = [&](int i) {
    const int s = i / kLevels, lv = i % kLevels;
    const cv::Mat& img = image(s, lv);
    if (img.cols < profile_.face.width || img.rows < profile_.face.height) return;
    const Side sd = s == 0 ? Side::kLeft : Side::kRight;
    SideState& st = side(sd);
    scan::RecognitionParams p = params;
    if (last_side_ == sd) {
      // Where the face was last seen, at this level: the scan descends from there too.
      const cv::Point2d at = pyramid_.from_base(last_seen_, lv);
      p.hint = {static_cast<int>(std::lround(at.x)), static_cast<int>(std::lround(at.y))};
    }
    results[static_cast<size_t>(i)] = st.scans[static_cast<size_t>(lv)]->scan(img, st.nets->recognizer, p);
  };
  if (run_) {
    run_(2 * kLevels, task);
  } else {
    for (int i = 0; i < 2 * kLevels; ++i) task(i);
  }
  for (int s = 0; s < 2; ++s) {
    SideState& st = side(s == 0 ? Side::kLeft : Side::kRight);
    SideCandidate& best = s == 0 ? l : r;
    best = {};
    for (int lv = 0; lv < kLevels; ++lv) {
      const scan::ScanResult& res = results[static_cast<size_t>(s) * kLevels + static_cast<size_t>(lv)];
      best.evaluations += res.evaluations;
      if (!res.found || res.sad >= best.sad) continue;
      const cv::Mat& img = image(s, lv);
      if (!st.backgrounds.empty() &&
          !st.backgrounds[static_cast<size_t>(lv)]->is_face(img, res.position, res.sad)) {
        best.background_rejected = true;
        continue;
      }
      best.found = true;
      best.level = lv;
      best.position = res.position;
      best.sad = res.sad;
      best.confidence = res.confidence;
    }
  }
}

void Tracker::lose() {
  mode_ = Mode::kRecognize;
  tracked_ = Side::kNone;
  level_ = -1;
  position_.reset();
  disparity_.reset();
  smoother_.reset();
}

void Tracker::reset() {
  lose();
  last_side_ = Side::kNone;
}

bool Tracker::lock_on(Pose& pose, const SideCandidate& l, const SideCandidate& r) {
  const Side s = arbitrate(l, r);
  if (s == Side::kNone) return false;
  const SideCandidate* chosen = s == Side::kLeft ? &l : &r;
  mode_ = Mode::kTrack;
  tracked_ = s;
  level_ = chosen->level;
  position_.reset();
  disparity_.reset();
  smoother_.reset();
  current_ = chosen->position;
  position_.update(cv::Point2d(current_));
  pose.confidence = chosen->confidence;
  return true;
}

Pose Tracker::process(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right) {
  Pose pose;
  pose.frame_id = frame_id;
  pose.mode = mode_;
  if (mode_ == Mode::kRecognize) {
    SideCandidate l, r;
    recognize(left, right, l, r);
    pose.evaluations = l.evaluations + r.evaluations;
    if (!lock_on(pose, l, r)) return pose;
  } else {
    SideState& st = side(tracked_);
    const cv::Mat& img = (tracked_ == Side::kLeft ? left : right).level[level_];
    const cv::Point2d p = position_.next();
    const scan::SearchResult res = st.search->search(
        img, cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))),
        st.nets->detector, st.nets->tracker, config_.detection_threshold);
    pose.evaluations = res.detector_evaluations + res.tracker_evaluations;
    if (!res.found) {
      lose();
      if (!config_.recognize_on_loss) return pose;
      // The face left the predicted window (a jump larger than w/2, or a fast move): recognize it in
      // this same frame rather than report it lost and wait for the next.
      SideCandidate lc, rc;
      recognize(left, right, lc, rc);
      pose.evaluations += lc.evaluations + rc.evaluations;
      pose.mode = Mode::kRecognize;
      if (!lock_on(pose, lc, rc)) return pose;
    } else {
      current_ = res.position;
      position_.update(cv::Point2d(current_));
      pose.confidence = res.tracker_confidence;
    }
  }
  pose.located = true;
  pose.side = tracked_;
  pose.level = level_;
  locate_3d(pose, left, right, pose.mode == Mode::kTrack);
  last_side_ = tracked_;
  last_seen_ = pose.centre;
  return pose;
}

void Tracker::locate_3d(Pose& pose, const ImagePyramid& left, const ImagePyramid& right, bool tracking) {
  const pyramid::Pyramid& pyr = pyramid_;
  const cv::Point centre_l = current_;
  const cv::Size face = profile_.face;
  const cv::Rect window_l(centre_l.x - face.width / 2, centre_l.y - face.height / 2, face.width, face.height);
  const cv::Rect window = pyr.rect_to_base(window_l, level_);
  const cv::Point2d centre = pyr.to_base(cv::Point2d(centre_l), level_);
  pose.centre = centre;
  pose.window = window.size();
  const Side s = tracked_ == Side::kLeft ? Side::kLeft : Side::kRight;
  stereo::Match m;
  if (tracking && disparity_.has_value()) {
    m = matcher_.match_around(left.level[0], right.level[0], s, window, disparity_.next(),
                              config_.disparity_margin);
    if (m.reject == stereo::Reject::RangeEdge)
      m = matcher_.match(left.level[0], right.level[0], s, window, d_min_, d_max_);
  } else {
    m = matcher_.match(left.level[0], right.level[0], s, window, d_min_, d_max_);
  }
  pose.stereo = m.reject;
  if (!m.ok()) return;
  const double x_left = m.x_left + (centre.x - window.x);
  const auto p = triangulator_.triangulate(x_left, centre.y, m.disparity);
  if (!p) return;
  pose.valid = true;
  pose.disparity = m.disparity;
  pose.raw_mm = *p;
  pose.smoothed_mm = smoother_.push(*p);
  disparity_.update(m.disparity);
}

}  // namespace headtrack::track
