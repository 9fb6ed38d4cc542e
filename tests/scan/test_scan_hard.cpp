// The recognition scan on the hard scenes of the tune split (sim/hard_scenes.hpp): every face set, face
// windows 36-100 px tall of several aspects, roll up to 15 degrees, sub-pixel places over the whole view,
// sensor effects, other people. The held-out report split is never run here: bench/bench_recognition
// reports on it.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "net/training.hpp"
#include "pyramid/pyramid.hpp"
#include "sim/face_sets.hpp"
#include "sim/hard_scenes.hpp"
#include "support/test_support.hpp"
#include "trials/recognition_check.hpp"

namespace headtrack::scan {
namespace {

using eval::CheckTally;
using eval::ExhaustiveResults;
using eval::kCheckLevels;
using eval::RecognitionCheck;
using eval::SceneCheck;

const sim::FaceSets* tune_sets() {
  static const std::optional<sim::FaceSets> s = []() -> std::optional<sim::FaceSets> {
    const auto dir = test::data_dir();
    if (!dir) return std::nullopt;
    sim::FaceSets f = sim::load_face_sets(*dir, sim::FaceSplit::kTune);
    for (const auto& m : f.missing) std::printf("face sets: left out: %s\n", m.c_str());
    if (f.people.empty()) return std::nullopt;
    return f;
  }();
  return s ? &*s : nullptr;
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atoi(v) : fallback;
}

std::map<uint64_t, ExhaustiveResults> read_exhaustive_cache(const std::string& file) {
  std::map<uint64_t, ExhaustiveResults> m;
  std::ifstream in(file);
  uint64_t seed = 0;
  size_t cam = 0, level = 0;
  ScanResult r;
  int found = 0;
  while (in >> seed >> cam >> level >> r.position.x >> r.position.y >> r.sad >> r.index >> r.confidence >>
         r.evaluations >> found) {
    r.found = found != 0;
    m[seed][cam][level] = r;
  }
  return m;
}

void write_exhaustive_cache(const std::string& file, const std::map<uint64_t, ExhaustiveResults>& m) {
  std::ofstream out(file);
  out.precision(17);
  for (const auto& [seed, e] : m) {
    for (size_t cam = 0; cam < 2; ++cam) {
      for (size_t l = 0; l < kCheckLevels; ++l) {
        const ScanResult& r = e[cam][l];
        out << seed << ' ' << cam << ' ' << l << ' ' << r.position.x << ' ' << r.position.y << ' ' << r.sad
            << ' ' << r.index << ' ' << r.confidence << ' ' << r.evaluations << ' ' << (r.found ? 1 : 0)
            << '\n';
      }
    }
  }
}

TEST(HardScenes, EveryFaceSetOfTheTuneSplitIsThere) {
  const sim::FaceSets* sets = tune_sets();
  if (sets == nullptr) GTEST_SKIP() << test::data_dir_hint();
  std::map<std::string, int> count;
  for (const auto& p : sets->people) {
    ++count[p.set];
    EXPECT_FALSE(p.training.empty()) << p.id;
    EXPECT_FALSE(p.test.empty()) << p.id;
  }
  EXPECT_EQ(count["orl"], 20);
  EXPECT_EQ(count["lfw"], 50);
  EXPECT_EQ(count["dlib"], 18);
  EXPECT_EQ(count["video"], 1);
}

TEST(HardScenes, AreDrawnFromTheSeedAndHoldTheUser) {
  const sim::FaceSets* sets = tune_sets();
  if (sets == nullptr) GTEST_SKIP() << test::data_dir_hint();
  sim::HardSceneMaker maker(*sets, *test::data_dir());
  const uint64_t seed = test::seed();
  const sim::HardScene a = maker.make(seed), b = maker.make(seed);
  EXPECT_EQ(cv::norm(a.frame[0], b.frame[0], cv::NORM_INF), 0);
  EXPECT_EQ(a.training[1], b.training[1]);
  for (int i = 0; i < 20; ++i) {
    const sim::HardScene s = maker.make(seed + static_cast<uint64_t>(i));
    EXPECT_GE(s.window.height, 36);
    EXPECT_LE(s.window.height, 100);
    EXPECT_EQ(s.training[0].size(), 512 * sim::HardSceneMaker::vector_length(s.window));
    for (size_t cam = 0; cam < 2; ++cam) {
      const cv::Point2d t = s.truth[cam];
      EXPECT_GE(t.x, s.window.width / 2.0) << "seed " << s.seed;
      EXPECT_LT(t.x, s.image.width - s.window.width / 2.0) << "seed " << s.seed;
      // The user is drawn there: the frame differs from the empty rig at the face centre far more than
      // the sensor noise.
      const cv::Rect r(cv::Point(static_cast<int>(t.x) - 4, static_cast<int>(t.y) - 4), cv::Size(9, 9));
      EXPECT_GT(cv::norm(s.frame[cam](r), s.empty[cam](r), cv::NORM_L1) / 81.0, 4.0) << "seed " << s.seed;
    }
    EXPECT_DOUBLE_EQ(s.truth[0].y, s.truth[1].y);
    EXPECT_GT(s.truth[0].x, s.truth[1].x);
    if (const char* dir = std::getenv("HEADTRACK_DUMP_SCENES")) {
      cv::Mat both;
      cv::hconcat(s.frame[0], s.frame[1], both);
      cv::imwrite(std::string(dir) + "/scene_" + std::to_string(i) + ".png", both);
    }
  }
}

TEST(RecognitionScanHard, AgreesWithTheExhaustiveScanOnTheTuneSplit) {
  const sim::FaceSets* sets = tune_sets();
  if (sets == nullptr) GTEST_SKIP() << test::data_dir_hint();
  sim::HardSceneMaker maker(*sets, *test::data_dir());
  RecognitionCheck check;
  CheckTally tally;
  const uint64_t seed = test::seed();
  const int scenes = env_int("HEADTRACK_HARD_SCENES", 40);
  const RecognitionParams params;
  // HEADTRACK_EXHAUSTIVE_CACHE=FILE keeps the exhaustive results by scene seed between runs (for trying
  // scan parameters on the same scenes).
  std::map<uint64_t, ExhaustiveResults> cache;
  const char* cache_file = std::getenv("HEADTRACK_EXHAUSTIVE_CACHE");
  if (cache_file != nullptr) cache = read_exhaustive_cache(cache_file);
  for (int i = 0; i < scenes; ++i) {
    const uint64_t scene_seed = seed * 1000 + static_cast<uint64_t>(i);
    const sim::HardScene s = maker.make(scene_seed);
    auto it = cache.find(scene_seed);
    if (it == cache.end()) it = cache.emplace(scene_seed, check.exhaustive(s)).first;
    const SceneCheck sc = check.check(s, params, &it->second);
    tally.add(s, sc);
  }
  if (cache_file != nullptr) write_exhaustive_cache(cache_file, cache);
  for (const auto& m : tally.misses()) std::printf("  miss: %s\n", m.c_str());
  std::printf("%s", tally.table().c_str());
  const auto& t = tally.total();
  EXPECT_GE(static_cast<double>(t.hits) / t.frames, 0.9);
}

}  // namespace
}  // namespace headtrack::scan
