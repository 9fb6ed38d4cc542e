#include "trials/recognition_check.hpp"

#include <fmt/format.h>

#include <ctime>
#include <memory>
#include <vector>

#include "net/som_bank.hpp"
#include "net/training.hpp"
#include "pyramid/pyramid.hpp"

namespace headtrack::eval {

namespace {

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) / 1e3;
}

bool within1(cv::Point a, cv::Point b) {
  return std::abs(a.x - b.x) <= 1 && std::abs(a.y - b.y) <= 1;
}

// The lowest SAD of the three levels, the lower level on ties; -1 when none scored a window.
int best_level(const std::array<scan::ScanResult, kCheckLevels>& r) {
  int best = -1;
  for (int l = 0; l < kCheckLevels; ++l) {
    if (r[static_cast<size_t>(l)].index == UINT32_MAX) continue;
    if (best < 0 || r[static_cast<size_t>(l)].sad < r[static_cast<size_t>(best)].sad) best = l;
  }
  return best;
}

}  // namespace

namespace {

// The recognizer of camera `cam` and its image's three levels.
struct CameraInput {
  net::SomBank recognizer;
  std::array<cv::Mat, kCheckLevels> levels;
};

CameraInput camera_input(const sim::HardScene& scene, size_t cam, const pyramid::Pyramid& pyr) {
  CameraInput in{
      net::train_recognizer(net::SomBank(scene.window.width, scene.window.height, scene.training[cam])), {}};
  in.levels[0] = scene.frame[cam];
  pyr.process(in.levels[0], std::span<cv::Mat>(in.levels.data() + 1, kCheckLevels - 1));
  return in;
}

pyramid::Pyramid pyramid_of(const sim::HardScene& scene) {
  return pyramid::Pyramid(pyramid::PyramidConfig{scene.image, 1.2, kCheckLevels - 1});
}

}  // namespace

ExhaustiveResults RecognitionCheck::exhaustive(const sim::HardScene& scene) {
  ExhaustiveResults out{};
  const int w = scene.window.width, h = scene.window.height;
  const pyramid::Pyramid pyr = pyramid_of(scene);
  scan::ExhaustiveScan ex(w, h, *kernels_);
  for (size_t cam = 0; cam < 2; ++cam) {
    const CameraInput in = camera_input(scene, cam, pyr);
    for (size_t l = 0; l < kCheckLevels; ++l) {
      const cv::Mat& img = in.levels[l];
      if (img.cols >= w && img.rows >= h) out[cam][l] = ex.scan(img, in.recognizer);
    }
  }
  return out;
}

SceneCheck RecognitionCheck::check(const sim::HardScene& scene, const scan::RecognitionParams& params,
                                   const ExhaustiveResults* exhaustive) {
  SceneCheck out;
  const int w = scene.window.width, h = scene.window.height;
  const pyramid::Pyramid pyr = pyramid_of(scene);
  for (size_t cam = 0; cam < 2; ++cam) {
    CameraCheck& cc = out.camera[cam];
    const CameraInput in = camera_input(scene, cam, pyr);
    std::array<scan::ScanResult, kCheckLevels> seeded{};
    const std::array<scan::ScanResult, kCheckLevels> full =
        exhaustive != nullptr ? (*exhaustive)[cam] : seeded;
    // The tracker keeps its scans (and the sub-banks they build once per bank) from frame to frame: the
    // time is that of a second scan of the same image.
    std::vector<std::unique_ptr<scan::RecognitionScan>> scans;
    for (const cv::Mat& img : in.levels) {
      scans.push_back(std::make_unique<scan::RecognitionScan>(w, h, img.size(), *kernels_));
      if (img.cols >= w && img.rows >= h) scans.back()->scan(img, in.recognizer, params);
    }
    const double t0 = thread_cpu_us();
    for (size_t l = 0; l < kCheckLevels; ++l) {
      const cv::Mat& img = in.levels[l];
      if (img.cols >= w && img.rows >= h) seeded[l] = scans[l]->scan(img, in.recognizer, params);
    }
    cc.scan_us = thread_cpu_us() - t0;
    for (size_t l = 0; l < kCheckLevels; ++l) {
      LevelCheck& lc = cc.level[l];
      lc.scan = seeded[l];
      lc.exhaustive = full[l];
      lc.hit = exhaustive != nullptr && lc.scan.index != UINT32_MAX &&
               within1(lc.scan.position, lc.exhaustive.position);
    }
    cc.scan_level = best_level(seeded);
    if (exhaustive == nullptr) continue;
    cc.exhaustive_level = best_level(full);
    cc.hit = cc.scan_level >= 0 && cc.scan_level == cc.exhaustive_level &&
             within1(seeded[static_cast<size_t>(cc.scan_level)].position,
                     full[static_cast<size_t>(cc.exhaustive_level)].position);
    const auto near_truth = [&](int level, cv::Point p) {
      if (level < 0) return false;
      const cv::Point2d t = pyr.from_base(scene.truth[cam], level);
      const cv::Point2d s = pyr.scale(level);
      return std::abs(p.x - t.x) <= w / 10.0 * scene.scale / s.x + 1 &&
             std::abs(p.y - t.y) <= h / 10.0 * scene.scale / s.y + 1;
    };
    cc.on_target =
        near_truth(cc.exhaustive_level, full[static_cast<size_t>(std::max(0, cc.exhaustive_level))].position);
    cc.scan_on_target =
        near_truth(cc.scan_level, seeded[static_cast<size_t>(std::max(0, cc.scan_level))].position);
  }
  return out;
}

void CheckTally::add(const sim::HardScene& scene, const SceneCheck& check) {
  const int h = scene.window.height;
  const std::string size = h < 50   ? "window 36-49 px tall"
                           : h < 70 ? "window 50-69 px tall"
                                    : "window 70-100 px tall";
  for (size_t cam = 0; cam < 2; ++cam) {
    const CameraCheck& c = check.camera[cam];
    const std::string image = fmt::format("{}x{} images", scene.image.width, scene.image.height);
    for (Row* r : {&by_set_[scene.set], &by_size_[size], &by_image_[image], &total_}) {
      ++r->frames;
      r->hits += c.hit;
      r->on_target += c.on_target;
      r->scan_on_target += c.scan_on_target;
      r->scan_us += c.scan_us;
      for (const LevelCheck& l : c.level) {
        r->scan_evaluations += l.scan.evaluations;
        r->exhaustive_evaluations += l.exhaustive.evaluations;
      }
    }
    if (!c.hit) {
      const auto& s = c.level[static_cast<size_t>(std::max(0, c.scan_level))].scan;
      const auto& e = c.level[static_cast<size_t>(std::max(0, c.exhaustive_level))].exhaustive;
      misses_.push_back(fmt::format(
          "seed {} {} {} {}x{} {} {}: scan level {} ({},{}) {:.2f} %, exhaustive level {} ({},{}) {:.2f} %{}",
          scene.seed, scene.identity, scene.background, scene.window.width, scene.window.height,
          scene.image.width, cam == 0 ? "left" : "right", c.scan_level, s.position.x, s.position.y,
          s.confidence, c.exhaustive_level, e.position.x, e.position.y, e.confidence,
          c.on_target ? " (the user)" : ""));
    }
  }
}

std::string CheckTally::table() const {
  std::string t =
      "| frames of | frames | within 1 px of the exhaustive best | exhaustive best on the user | scan's best "
      "on "
      "the user | evaluations per frame (scan / exhaustive) | scan CPU ms per frame |\n"
      "|---|---:|---:|---:|---:|---:|---:|\n";
  const auto row = [&](const std::string& name, const Row& r) {
    const double n = std::max(1, r.frames);
    t += fmt::format("| {} | {} | {:.1f} % | {:.1f} % | {:.1f} % | {:.0f} / {:.0f} | {:.2f} |\n", name,
                     r.frames, 100.0 * r.hits / n, 100.0 * r.on_target / n, 100.0 * r.scan_on_target / n,
                     static_cast<double>(r.scan_evaluations) / n,
                     static_cast<double>(r.exhaustive_evaluations) / n, r.scan_us / n / 1000.0);
  };
  for (const auto& [k, r] : by_set_) row(k, r);
  for (const auto& [k, r] : by_size_) row(k, r);
  for (const auto& [k, r] : by_image_) row(k, r);
  row("all", total_);
  return t;
}

}  // namespace headtrack::eval
