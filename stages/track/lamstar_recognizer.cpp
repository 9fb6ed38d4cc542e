#include "track/lamstar_recognizer.hpp"

#include <chrono>
#include <cmath>

#include "io/frame_source.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

fs::path lamstar_model_file(const fs::path& profile_folder, Side side) {
  return profile_folder / (side == Side::kRight ? "right_lamstar.bin" : "left_lamstar.bin");
}

LamstarRecognizer::LamstarRecognizer(lamstar::Model left, lamstar::Model right, const kernels::Table& kernels)
    : left_(std::move(left)), right_(std::move(right)) {
  for (int s = 0; s < 2; ++s) {
    for (int l = 0; l < kLevels; ++l)
      scans_.push_back(std::make_unique<lamstar::LevelScan>(s == 0 ? left_ : right_, kernels));
  }
}

void LamstarRecognizer::recognize(const ImagePyramid& left, const ImagePyramid& right, const TaskRunner& run,
                                  SideCandidate& l, SideCandidate& r) {
  std::array<lamstar::Hit, 2 * kLevels> best{};
  std::array<bool, 2 * kLevels> any{};
  std::array<uint64_t, 2 * kLevels> evaluations{};
  run(2 * kLevels, [&](int i) {
    const auto k = static_cast<size_t>(i);
    const int s = i / kLevels, lv = i % kLevels;
    lamstar::LevelScan& scan = *scans_[k];
    const uint64_t before = scan.evaluations();
    const auto& hits = scan.scan((s == 0 ? left : right).level[static_cast<size_t>(lv)], {});
    evaluations[k] = scan.evaluations() - before;
    any[k] = !hits.empty();
    if (any[k]) best[k] = hits.front();
  });
  for (int s = 0; s < 2; ++s) {
    SideCandidate& c = s == 0 ? l : r;
    c = {};
    double top = -2;
    for (int lv = 0; lv < kLevels; ++lv) {
      const size_t k = static_cast<size_t>(s) * kLevels + static_cast<size_t>(lv);
      c.evaluations += evaluations[k];
      if (!any[k] || best[k].output.margin <= top) continue;
      top = best[k].output.margin;
      c.found = true;
      c.level = lv;
      c.position = best[k].centre;
      c.sad = static_cast<uint32_t>(std::lround((1.0 - top) * 1e8));
      c.confidence = (1.0 - top) * 50.0;
    }
  }
}

std::unique_ptr<LamstarRecognizer> load_lamstar_recognizer(const fs::path& profiles, const Profile& profile,
                                                           const kernels::Table& kernels) {
  const fs::path folder = profiles / profile.user;
  std::array<std::optional<lamstar::Model>, 2> models;
  for (Side side : {Side::kLeft, Side::kRight}) {
    const fs::path file = lamstar_model_file(folder, side);
    if (!fs::exists(file)) {
      throw io::InputError("'" + file.string() + "': missing (no LAMSTAR model in the profile of '" +
                           profile.user + "': train the user with --recognizer lamstar)");
    }
    lamstar::Model m = lamstar::load_model(file);
    if (m.face() != profile.face) {
      throw io::InputError("'" + file.string() + "': trained for a " + std::to_string(m.face().width) + "x" +
                           std::to_string(m.face().height) + " face window, the profile's is " +
                           std::to_string(profile.face.width) + "x" + std::to_string(profile.face.height));
    }
    models[side == Side::kLeft ? 0 : 1].emplace(std::move(m));
  }
  return std::make_unique<LamstarRecognizer>(std::move(*models[0]), std::move(*models[1]), kernels);
}

LamstarTraining::LamstarTraining(cv::Size face, const lamstar::LamstarParams& params,
                                 const kernels::Table& kernels)
    : left_(face, params, kernels),
      right_(
          face,
          [&] {
            lamstar::LamstarParams p = params;
            p.seed = params.seed + 1;  // the right camera's own presentation order
            return p;
          }(),
          kernels) {}

std::function<void(const cv::Mat&, const cv::Mat&, cv::Point, cv::Point)> LamstarTraining::hook() {
  return [this](const cv::Mat& l, const cv::Mat& r, cv::Point cl, cv::Point cr) {
    const auto start = Clock::now();
    left_.add_face(l, cl);
    right_.add_face(r, cr);
    collect_seconds_ += seconds_since(start);
  };
}

LamstarTraining::Result LamstarTraining::train(const Background& background) {
  const auto start = Clock::now();
  if (left_.faces() == 0) throw std::invalid_argument("LAMSTAR training: no training frame was collected");
  left_.add_background(background.left, kLevels);
  right_.add_background(background.right, kLevels);
  lamstar::TrainingReport lr, rr;
  lamstar::Model lm = left_.train(&lr);
  lamstar::Model rm = right_.train(&rr);
  Result out{std::move(lm), std::move(rm), lr, rr, 0};
  out.seconds = collect_seconds_ + seconds_since(start);
  return out;
}

void LamstarTraining::save(const Result& result, const fs::path& folder) {
  lamstar::save_model(lamstar_model_file(folder, Side::kLeft), result.left);
  lamstar::save_model(lamstar_model_file(folder, Side::kRight), result.right);
}

}  // namespace headtrack::track
