#include "track/training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <sstream>

#include <fmt/format.h>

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

// Median and maximum confidence of each training vector against the best of `banks` (one bank: that
// bank's).
std::pair<double, double> confidence_stats(const std::vector<const net::SomBank*>& banks,
                                           const net::SomBank& samples, const kernels::Table& k) {
  std::vector<double> c;
  c.reserve(samples.count());
  for (size_t i = 0; i < samples.count(); ++i) {
    double best = 100;
    for (const net::SomBank* bank : banks)
      best = std::min(best, bank->confidence(bank->winner(samples.vector(i), k).sad));
    c.push_back(best);
  }
  if (c.empty()) return {0, 0};
  std::sort(c.begin(), c.end());
  return {c[c.size() / 2], c.back()};
}

net::SomBank subset(const net::SomBank& all, const std::vector<size_t>& frames) {
  net::SomBank b(all.width(), all.height(), frames.size());
  for (size_t i : frames) b.push_back(all.vector(i));
  return b;
}

// k-means of the frames (both cameras' windows) by SAD to the clusters' means, from `start`.
std::vector<std::vector<size_t>> appearance_clusters(const net::SomBank& left, const net::SomBank& right,
                                                     std::vector<std::vector<size_t>> parts) {
  const size_t n = left.count(), ll = left.length(), lr = right.length();
  std::vector<int> of(n, -1);
  for (;;) {
    for (int iteration = 0; iteration < 30; ++iteration) {
      // The means, rounded to bytes.
      const size_t k = parts.size();
      std::vector<std::vector<uint8_t>> mean(k, std::vector<uint8_t>(ll + lr));
      for (size_t c = 0; c < k; ++c) {
        std::vector<double> sum(ll + lr, 0.0);
        for (size_t i : parts[c]) {
          for (size_t j = 0; j < ll; ++j) sum[j] += left.vector(i)[j];
          for (size_t j = 0; j < lr; ++j) sum[ll + j] += right.vector(i)[j];
        }
        const double m = static_cast<double>(std::max<size_t>(1, parts[c].size()));
        for (size_t j = 0; j < ll + lr; ++j) mean[c][j] = static_cast<uint8_t>(std::lround(sum[j] / m));
      }
      bool moved = false;
      std::vector<std::vector<size_t>> next(k);
      for (size_t i = 0; i < n; ++i) {
        uint64_t best = UINT64_MAX;
        int at = 0;
        for (size_t c = 0; c < k; ++c) {
          uint64_t d = 0;
          for (size_t j = 0; j < ll; ++j)
            d += static_cast<uint64_t>(std::abs(left.vector(i)[j] - mean[c][j]));
          for (size_t j = 0; j < lr; ++j)
            d += static_cast<uint64_t>(std::abs(right.vector(i)[j] - mean[c][ll + j]));
          if (d < best) {  // ties to the lower cluster
            best = d;
            at = static_cast<int>(c);
          }
        }
        moved |= of[i] != at;
        of[i] = at;
        next[static_cast<size_t>(at)].push_back(i);
      }
      parts = std::move(next);
      if (!moved) break;
    }
    // A cluster too small to train a detector from is dissolved, and the rest clustered again.
    const auto small = std::min_element(parts.begin(), parts.end(),
                                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
    if (parts.size() == 1 || small->size() >= static_cast<size_t>(kMinBankFrames)) break;
    parts.erase(small);
    std::fill(of.begin(), of.end(), -1);
  }
  return parts;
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

std::vector<std::vector<size_t>> split_training(const net::SomBank& left, const net::SomBank& right,
                                                int banks, BankSplit split,
                                                const kernels::Table& /*kernels*/) {
  const size_t n = left.count();
  if (right.count() != n)
    throw std::invalid_argument("split_training: the cameras' training sets differ in size");
  if (banks < 1 || banks > kMaxBanks)
    throw std::invalid_argument("the number of recognizer banks must be 1 to " + std::to_string(kMaxBanks));
  if (banks > 1 && n < static_cast<size_t>(banks) * kMinBankFrames) {
    throw std::invalid_argument(std::to_string(banks) + " recognizer banks need at least " +
                                std::to_string(banks * kMinBankFrames) + " training frames (" +
                                std::to_string(kMinBankFrames) + " a bank), the session has " +
                                std::to_string(n));
  }
  std::vector<std::vector<size_t>> parts(static_cast<size_t>(banks));
  const auto k = static_cast<size_t>(banks);
  for (size_t i = 0; i < n; ++i) parts[i * k / n].push_back(i);
  if (banks == 1 || split == BankSplit::kTime || split == BankSplit::kNone) return parts;
  return appearance_clusters(left, right, std::move(parts));
}

void train_banks(Profile& p, const net::SomBank& left, const net::SomBank& right, int banks, BankSplit split,
                 uint64_t seed, const kernels::Table& kernels,
                 const std::function<void(const std::string&)>& progress) {
  const auto tell = [&](const std::string& what) {
    return [&progress, what] {
      if (progress) progress(what);
    };
  };
  p.extra_banks.clear();
  p.bank_split = BankSplit::kNone;
  p.bank0_frames = static_cast<int>(left.count());
  std::vector<const net::SomBank*> rec_l, rec_r, det_l, det_r;
  if (banks == 1) {
    // The thesis's profile, exactly as before there were several banks.
    p.left = train_camera_nets(left, seed, kernels, tell("left banks"));
    p.right = train_camera_nets(right, seed + 2, kernels, tell("right banks"));
  } else {
    const std::vector<std::vector<size_t>> parts = split_training(left, right, banks, split, kernels);
    p.bank_split = parts.size() > 1 ? split : BankSplit::kNone;
    for (size_t k = 0; k < parts.size(); ++k) {
      const uint64_t s = seed + 4 * k;
      const std::string of = parts.size() > 1 ? fmt::format(" (bank {} of {})", k + 1, parts.size()) : "";
      CameraNets l = train_camera_nets(subset(left, parts[k]), s, kernels, tell("left banks" + of));
      CameraNets r = train_camera_nets(subset(right, parts[k]), s + 2, kernels, tell("right banks" + of));
      if (k == 0) {
        p.left = std::move(l);
        p.right = std::move(r);
        p.bank0_frames = static_cast<int>(parts[k].size());
      } else {
        p.extra_banks.push_back({std::move(l), std::move(r), static_cast<int>(parts[k].size()), {}});
      }
    }
  }
  for (int k = 0; k < p.bank_count(); ++k) {
    rec_l.push_back(&p.nets(k, true).recognizer);
    rec_r.push_back(&p.nets(k, false).recognizer);
    det_l.push_back(&p.nets(k, true).detector);
    det_r.push_back(&p.nets(k, false).detector);
  }
  const auto [rl_med, rl_max] = confidence_stats(rec_l, left, kernels);
  const auto [rr_med, rr_max] = confidence_stats(rec_r, right, kernels);
  const auto [dl_med, dl_max] = confidence_stats(det_l, left, kernels);
  const auto [dr_med, dr_max] = confidence_stats(det_r, right, kernels);
  p.recognizer_confidence_median = std::max(rl_med, rr_med);
  p.recognizer_confidence_max = std::max(rl_max, rr_max);
  p.detector_confidence_median = std::max(dl_med, dr_med);
  p.detector_confidence_max = std::max(dl_max, dr_max);
}

void add_banks(Profile& p, const Profile& s) {
  if (s.face != p.face) {
    throw std::invalid_argument(fmt::format(
        "the profile's face window is {}x{}, this session's {}x{}: banks compare on one window size",
        p.face.width, p.face.height, s.face.width, s.face.height));
  }
  if (!s.rig.matches(p.rig))
    throw std::invalid_argument("the profile was trained on another rig (" + p.rig.describe() + ")");
  if (p.bank_count() + s.bank_count() > kMaxBanks) {
    throw std::invalid_argument(fmt::format("the profile has {} banks, this session {}: at most {} in all",
                                            p.bank_count(), s.bank_count(), kMaxBanks));
  }
  p.extra_banks.push_back({s.left, s.right, s.bank0_frames, s.trained_from});
  for (const ExtraBank& e : s.extra_banks) p.extra_banks.push_back(e);
  p.bank_split = BankSplit::kSessions;
  p.training_frames += s.training_frames;
  p.training_seconds += s.training_seconds;
  p.corrections += s.corrections;
  p.trained_at = s.trained_at;
  p.recognizer_confidence_median = std::max(p.recognizer_confidence_median, s.recognizer_confidence_median);
  p.recognizer_confidence_max = std::max(p.recognizer_confidence_max, s.recognizer_confidence_max);
  p.detector_confidence_median = std::max(p.detector_confidence_median, s.detector_confidence_median);
  p.detector_confidence_max = std::max(p.detector_confidence_max, s.detector_confidence_max);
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
  train_banks(p, collect_l.training_set(), collect_r.training_set(), options.banks, options.bank_split,
              options.seed, kernels, [&](const std::string& what) {
                if (progress) progress(n, n, what.c_str());
              });
  for (ExtraBank& e : p.extra_banks) e.trained_from = p.trained_from;
  p.training_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return p;
}

}  // namespace headtrack::track
