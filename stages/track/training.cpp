#include "track/training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <sstream>

#include "net/training.hpp"
#include "stereo/stereo_matcher.hpp"
#include "stereo/triangulation.hpp"
#include "train/training_collector.hpp"

namespace headtrack::track {
namespace {

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Median and maximum confidence of each training vector against a bank.
std::pair<double, double> confidence_stats(const net::SomBank& bank, const net::SomBank& samples,
                                           const kernels::Table& k) {
  std::vector<double> c;
  c.reserve(samples.count());
  for (size_t i = 0; i < samples.count(); ++i)
    c.push_back(bank.confidence(bank.winner(samples.vector(i), k).sad));
  if (c.empty()) return {0, 0};
  std::sort(c.begin(), c.end());
  return {c[c.size() / 2], c.back()};
}

}  // namespace

Ellipse parse_ellipse(const std::string& text) {
  std::istringstream in(text);
  int v[4];
  char comma = 0;
  for (int i = 0; i < 4; ++i) {
    if (!(in >> v[i])) throw std::invalid_argument("'" + text + "' is not cx,cy,w,h");
    if (i < 3 && (!(in >> comma) || comma != ','))
      throw std::invalid_argument("'" + text + "' is not cx,cy,w,h");
  }
  if (in >> comma) throw std::invalid_argument("'" + text + "' is not cx,cy,w,h (trailing characters)");
  if (v[2] < 8 || v[3] < 8)
    throw std::invalid_argument("'" + text + "': the face must be at least 8x8 pixels");
  return {{v[0], v[1]}, {v[2], v[3]}};
}

CameraNets train_camera_nets(const net::SomBank& training, uint64_t seed, const kernels::Table& kernels,
                             const std::function<void()>& after_recognizer) {
  CameraNets nets;
  nets.recognizer = net::train_recognizer(training);
  if (after_recognizer) after_recognizer();
  nets.detector = net::train_som(training, kDetectorVectors, net::SomParams{}, seed, kernels);
  nets.tracker = net::train_som(training, kTrackerVectors, net::SomParams{}, seed + 1, kernels);
  return nets;
}

CollectedTraining collect_training(io::FrameSource& source, Rig& rig, const TrainOptions& options,
                                   const TrainProgress& progress, const kernels::Table& kernels) {
  const cv::Size face = options.left.size;
  cv::Mat raw_l, raw_r;
  io::FrameInfo info;
  // Only level 0 is trained from: the front ends' reductions (process()) would be work thrown away.
  ImagePyramid left, right;
  cv::Mat scratch_l, scratch_r;
  CollectedTraining c;
  std::optional<train::TrainingCollector>& collect_l = c.left;
  std::optional<train::TrainingCollector>& collect_r = c.right;
  int n = 0;
  for (; n < options.frames; ++n) {
    if (!source.read(raw_l, raw_r, info)) {
      throw io::InputError(source.describe() + ": " + std::to_string(n) + " frames, training needs " +
                           std::to_string(options.frames));
    }
    rig.left->rectify(rig.left->shade(raw_l, scratch_l), left);
    rig.right->rectify(rig.right->shade(raw_r, scratch_r), right);
    if (n == 0) {
      const cv::Rect image(cv::Point(0, 0), left.level[0].size());
      const cv::Rect window_l(options.left.centre - cv::Point(face.width / 2, face.height / 2), face);
      if ((window_l & image) != window_l)
        throw std::invalid_argument("the left ellipse does not fit in the image");
      cv::Point right_centre;
      if (options.right) {
        if (options.right->size != face)
          throw std::invalid_argument("the right ellipse must have the left one's size");
        right_centre = options.right->centre;
      } else {
        // The right ellipse: the left face window matched along the same rows of the right image.
        const stereo::Triangulator t(rig.rectification.Q);
        stereo::MatcherConfig mc;
        mc.max_window_width = face.width;
        mc.max_window_height = face.height;
        mc.min_disparity = std::max(0, static_cast<int>(std::floor(t.disparity_at_depth(20000).value_or(0))));
        mc.max_disparity =
            std::clamp(static_cast<int>(std::ceil(t.disparity_at_depth(300).value_or(image.width))),
                       mc.min_disparity + 2, image.width - 1);
        stereo::StereoMatcher matcher(mc, kernels);
        const stereo::Match m = matcher.match(left.level[0], right.level[0], stereo::Side::kLeft, window_l);
        if (!m.ok()) {
          throw std::invalid_argument(
              std::string("the right ellipse could not be found by stereo matching (") +
              stereo::to_string(m.reject) + "): give --ellipse-right");
        }
        right_centre = {options.left.centre.x - static_cast<int>(std::lround(m.disparity)),
                        options.left.centre.y};
      }
      const cv::Rect window_r(right_centre - cv::Point(face.width / 2, face.height / 2), face);
      if ((window_r & image) != window_r)
        throw std::invalid_argument("the right ellipse does not fit in the image");
      collect_l.emplace(options.left.centre, face, static_cast<size_t>(options.frames), kernels);
      collect_r.emplace(right_centre, face, static_cast<size_t>(options.frames), kernels);
    }
    const cv::Point cl = collect_l->add(left.level[0]).centre;
    const cv::Point cr = collect_r->add(right.level[0]).centre;
    if (options.on_frame) options.on_frame(left.level[0], right.level[0], cl, cr);
    if (progress) progress(n + 1, options.frames, "frames");
  }
  c.frames = n;
  return c;
}

Profile train_user(io::FrameSource& source, Rig& rig, const TrainOptions& options,
                   const TrainProgress& progress, const kernels::Table& kernels) {
  const auto start = std::chrono::steady_clock::now();
  if (!valid_user_name(options.user))
    throw std::invalid_argument("user name '" + options.user + "' is not valid");
  const CollectedTraining c = collect_training(source, rig, options, progress, kernels);
  const train::TrainingCollector& collect_l = *c.left;
  const train::TrainingCollector& collect_r = *c.right;
  const int n = c.frames;
  const cv::Size face = options.left.size;
  Profile p;
  p.user = options.user;
  p.face = face;
  p.rig = rig.id;
  p.trained_at = utc_now();
  p.trained_from = source.describe();
  p.training_frames = n;
  p.first_left = collect_l.steps().front().centre;
  p.first_right = collect_r.steps().front().centre;
  for (const auto* col : {&collect_l, &collect_r}) {
    for (const auto& s : col->steps()) p.corrections += s.corrected;
  }
  auto banks_done = [&](const char* side) {
    return [&progress, n, side] {
      if (progress) progress(n, n, side);
    };
  };
  p.left = train_camera_nets(collect_l.training_set(), options.seed, kernels, banks_done("left banks"));
  p.right = train_camera_nets(collect_r.training_set(), options.seed + 2, kernels, banks_done("right banks"));
  const auto [rl_med, rl_max] = confidence_stats(p.left.recognizer, collect_l.training_set(), kernels);
  const auto [rr_med, rr_max] = confidence_stats(p.right.recognizer, collect_r.training_set(), kernels);
  const auto [dl_med, dl_max] = confidence_stats(p.left.detector, collect_l.training_set(), kernels);
  const auto [dr_med, dr_max] = confidence_stats(p.right.detector, collect_r.training_set(), kernels);
  p.recognizer_confidence_median = std::max(rl_med, rr_med);
  p.recognizer_confidence_max = std::max(rl_max, rr_max);
  p.detector_confidence_median = std::max(dl_med, dr_med);
  p.detector_confidence_max = std::max(dl_max, dr_max);
  p.training_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return p;
}

}  // namespace headtrack::track
