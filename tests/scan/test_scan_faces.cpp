// The scans on realistic scenes built from real faces and real backgrounds (see face_scenes.hpp).
// The goal of the issue that built the seeded hill-climbing scan (best first): it finds the exhaustive
// scan's best position (within 1 px) in at least 95 % of the frames with at least 20x fewer window
// evaluations. The screened scan, the default since, does far fewer evaluations and misses more of
// these frames (near-equal minima 2-5 px apart on the same face): it is held to what it does.
#include <gtest/gtest.h>

#include <map>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "face_scenes.hpp"
#include "net/training.hpp"
#include "scan/background_test.hpp"
#include "scan/recognition_scan.hpp"
#include "scan/window_search.hpp"
#include "support/test_support.hpp"

namespace headtrack::scan {
namespace {

using test::kFaceH;
using test::kFaceW;

const test::FaceData* face_data() {
  static const std::optional<test::FaceData> d = [] {
    const auto dir = test::data_dir();
    return dir ? test::load_face_data(*dir) : std::nullopt;
  }();
  return d ? &*d : nullptr;
}

#define REQUIRE_FACE_DATA()                 \
  const test::FaceData* data = face_data(); \
  if (data == nullptr) HEADTRACK_MISSING() << test::data_dir_hint();

const cv::Size kImage(320, 240);  // the thesis's image size

struct Scene {
  cv::Mat image;
  cv::Mat background;  // the same scene with nobody in view (the snapshot)
  cv::Point2d truth;   // centre of the target's face window
};

// The target (subject, view) at a random place, and two distractor faces (another
// ORL subject, an LFW face) where they do not overlap it.
Scene make_scene(const test::FaceData& data, int subject, int view, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(kFaceW, kImage.width - kFaceW),
      uy(kFaceH, kImage.height - kFaceH);
  std::uniform_real_distribution<double> gain(0.97, 1.03), scale(0.97, 1.03);
  Scene s;
  s.background = test::background_crop(data, kImage, rng);
  s.image = s.background.clone();
  s.truth = {ux(rng), uy(rng)};
  std::vector<cv::Point2d> placed{s.truth};
  auto free_place = [&] {
    for (;;) {
      const cv::Point2d p{ux(rng), uy(rng)};
      bool ok = true;
      for (const auto& q : placed) ok = ok && (std::abs(p.x - q.x) > 50 || std::abs(p.y - q.y) > 64);
      if (ok) {
        placed.push_back(p);
        return p;
      }
    }
  };
  test::paste_orl(s.image, data.orl[static_cast<size_t>(subject)][static_cast<size_t>(view)], s.truth,
                  test::kFaceScale * scale(rng), gain(rng));
  const auto other = static_cast<size_t>((subject + 1 + static_cast<int>(rng() % 39)) % 40);
  test::paste_orl(s.image, data.orl[other][rng() % 10], free_place(), test::kFaceScale * scale(rng),
                  gain(rng));
  test::paste_lfw(s.image, data.lfw[rng() % data.lfw.size()], free_place(), gain(rng));
  test::add_noise(s.image, 2.0, rng);
  return s;
}

// Leave-one-out: the bank is trained from the subject's other nine views (a training recording covers
// the poses the user will take, but never the very frame being tracked).
std::vector<int> training_views(int test_view) {
  std::vector<int> v;
  for (int i = 0; i < 10; ++i)
    if (i != test_view) v.push_back(i);
  return v;
}

struct Tally {
  Tally(const char* n, const RecognitionParams& p) : name(n), params(p) {}
  const char* name;
  RecognitionParams params;
  int hits = 0;
  int on_target = 0;
  uint64_t evaluations = 0;
  uint64_t worst = 0;
  std::vector<std::string> misses;
};

TEST(RecognitionScanFaces, FindsTheExhaustiveBestWithFarFewerEvaluations) {
  REQUIRE_FACE_DATA();
  std::mt19937_64 rng(test::seed());
  RecognitionScan seeded(kFaceW, kFaceH, kImage);
  ExhaustiveScan exhaustive(kFaceW, kFaceH);
  std::vector<Tally> tallies;
  tallies.push_back({"screened (default)", RecognitionParams{}});
  RecognitionParams screened_unbounded;
  screened_unbounded.bounded = false;
  tallies.push_back({"screened, unbounded", screened_unbounded});
  RecognitionParams best_first;
  best_first.order = SeedOrder::kBestFirst;
  tallies.push_back({"best-first", best_first});
  RecognitionParams thesis;
  thesis.order = SeedOrder::kThesis;
  tallies.push_back({"thesis order", thesis});
  RecognitionParams fewer = best_first;
  fewer.seed_fraction = 0.03;
  tallies.push_back({"best-first, 3 % seeds", fewer});
  RecognitionParams sharp = best_first;
  sharp.coarse_blur = 0;
  tallies.push_back({"best-first, sharp grid", sharp});
  RecognitionParams coarse_all = best_first;
  coarse_all.coarse_vectors = 0;
  tallies.push_back({"best-first, coarse all", coarse_all});
  RecognitionParams climb_all = best_first;
  climb_all.climb_vectors = 0;
  tallies.push_back({"best-first, climb all", climb_all});
  RecognitionParams unbounded = best_first;
  unbounded.bounded = false;
  tallies.push_back({"best-first, unbounded", unbounded});
  const int frames = 120;
  int exhaustive_on_target = 0;
  uint64_t exhaustive_evals = 0;
  for (int f = 0; f < frames; ++f) {
    const int subject = f % 40;
    const int view = static_cast<int>(rng() % 10);
    const net::SomBank recognizer =
        net::train_recognizer(test::training_set(*data, subject, training_views(view), rng));
    const Scene scene = make_scene(*data, subject, view, rng);
    if (f == 0 && std::getenv("HEADTRACK_DUMP_SCENE"))
      cv::imwrite(std::getenv("HEADTRACK_DUMP_SCENE"), scene.image);
    auto near_truth = [&](cv::Point p) {
      return std::abs(p.x - scene.truth.x) <= kFaceW / 10 && std::abs(p.y - scene.truth.y) <= kFaceH / 10;
    };
    const ScanResult b = exhaustive.scan(scene.image, recognizer);
    ASSERT_TRUE(b.found);
    exhaustive_evals += b.evaluations;
    exhaustive_on_target += near_truth(b.position);
    // The bounded result of each order, for its unbounded run to match.
    std::map<SeedOrder, ScanResult> bounded_result;
    for (Tally& t : tallies) {
      const ScanResult a = seeded.scan(scene.image, recognizer, t.params);
      if (t.params.bounded && !bounded_result.contains(t.params.order)) bounded_result[t.params.order] = a;
      if (!t.params.bounded) {  // the bounds change the work, never the result
        const ScanResult& r = bounded_result.at(t.params.order);
        EXPECT_EQ(a.position, r.position) << t.name << " frame " << f;
        EXPECT_EQ(a.sad, r.sad) << t.name << " frame " << f;
        EXPECT_EQ(a.index, r.index) << t.name << " frame " << f;
      }
      ASSERT_TRUE(a.found);
      t.evaluations += a.evaluations;
      t.worst = std::max(t.worst, a.evaluations);
      const bool hit =
          std::abs(a.position.x - b.position.x) <= 1 && std::abs(a.position.y - b.position.y) <= 1;
      t.hits += hit;
      t.on_target += near_truth(a.position);
      if (!hit) {
        char line[200];
        std::snprintf(line, sizeof line,
                      "frame %d: seeded (%d,%d) %.2f %%, exhaustive (%d,%d) %.2f %%, truth (%.1f,%.1f)", f,
                      a.position.x, a.position.y, a.confidence, b.position.x, b.position.y, b.confidence,
                      scene.truth.x, scene.truth.y);
        t.misses.push_back(line);
      }
    }
  }
  std::printf(
      "%d frames 320x240, face %dx%d; exhaustive: %.0f evaluations per frame, its best on the target face "
      "in %.1f %% of frames\n",
      frames, kFaceW, kFaceH, static_cast<double>(exhaustive_evals) / frames,
      100.0 * exhaustive_on_target / frames);
  for (const Tally& t : tallies) {
    for (const auto& m : t.misses) std::printf("  %s miss: %s\n", t.name, m.c_str());
    std::printf(
        "%-22s hit rate %5.1f %% (within 1 px of the exhaustive best), %6.0f evaluations per frame (%.1fx "
        "fewer; worst frame %llu), on the target face %.1f %%\n",
        t.name, 100.0 * t.hits / frames, static_cast<double>(t.evaluations) / frames,
        static_cast<double>(exhaustive_evals) / static_cast<double>(t.evaluations),
        static_cast<unsigned long long>(t.worst), 100.0 * t.on_target / frames);
  }
  const auto rates = [&](const Tally& t) {
    return std::pair{static_cast<double>(t.hits) / frames,
                     static_cast<double>(exhaustive_evals) / static_cast<double>(t.evaluations)};
  };
  // The hill-climbing scan (best first) and the goal, met on average but not on every draw of
  // 120 frames: measured over seeds 1, 3, 5, 7, 8 and CI's, 95.0-98.3 % at 29.5-29.8x fewer evaluations.
  // 96.7-98.3 % at 29.5-29.8x fewer evaluations.
  const auto [climb_rate, climb_ratio] = rates(tallies[2]);
  RecordProperty("best_first_hit_rate", std::to_string(climb_rate));
  EXPECT_GE(climb_rate, 0.93) << "best first";
  EXPECT_GE(climb_ratio, 20.0) << "best first";
  // The screened scan (the default). Measured over seeds 1-8 and CI's: 90.0-97.5 % (94.1 % on average
  // over 1-8) at 368-378x fewer evaluations; bench_recognition gives its held-out figures.
  const auto [hit_rate, ratio] = rates(tallies[0]);
  RecordProperty("hit_rate", std::to_string(hit_rate));
  RecordProperty("evaluation_ratio", std::to_string(ratio));
  EXPECT_GE(hit_rate, 0.87) << "screened";
  EXPECT_GE(ratio, 250.0) << "screened";
}

TEST(BackgroundTestFaces, RejectsTheSnapshotAndKeepsTheFace) {
  REQUIRE_FACE_DATA();
  std::mt19937_64 rng(test::seed());
  RecognitionScan seeded(kFaceW, kFaceH, kImage);
  const int frames = 30;
  int recognized = 0, kept = 0;
  for (int f = 0; f < frames; ++f) {
    const int subject = static_cast<int>(rng() % 40);
    const int view = static_cast<int>(rng() % 10);
    const net::SomBank recognizer =
        net::train_recognizer(test::training_set(*data, subject, training_views(view), rng));
    const Scene scene = make_scene(*data, subject, view, rng);
    BackgroundTest background(scene.background, kFaceW, kFaceH);
    // The recognizer's best on the empty scene itself is never a face.
    const ScanResult empty = seeded.scan(scene.background, recognizer);
    ASSERT_TRUE(empty.found);
    EXPECT_EQ(background.background_sad(scene.background, empty.position), 0u);
    EXPECT_FALSE(background.is_face(scene.background, empty.position, empty.sad)) << "frame " << f;
    // On the scene with the user in view, a recognized target passes the test.
    const ScanResult r = seeded.scan(scene.image, recognizer);
    if (std::abs(r.position.x - scene.truth.x) <= kFaceW / 10 &&
        std::abs(r.position.y - scene.truth.y) <= kFaceH / 10) {
      ++recognized;
      kept += background.is_face(scene.image, r.position, r.sad);
    }
  }
  std::printf("background test: %d of %d frames recognized on the target, %d of them kept as a face\n",
              recognized, frames, kept);
  EXPECT_GE(recognized, frames / 2);  // else the check below says little
  EXPECT_EQ(kept, recognized);
}

// Tracking consistency: the same face moved by d between two frames is found moved by d. (Where the
// "true" centre of a face in a pose outside the training set lies is a matter of definition; the shift
// between frames is not.)
TEST(WindowSearchFaces, RefindsAFaceMovedByAFewPixels) {
  REQUIRE_FACE_DATA();
  std::mt19937_64 rng(test::seed());
  WindowSearch search(kFaceW, kFaceH);
  // The subject is the unit that varies (a subject whose banks fit it badly misses most of its moves):
  // 20 subjects of 4 moves each, not 8 of 10, so one such subject cannot decide the test (seed
  // 3568882534 drew one: 71 of 80 with 8 subjects).
  const int subjects = 20, moves = 4;
  int within1 = 0, total = 0, lost = 0;
  int worst = 0;
  for (int s = 0; s < subjects; ++s) {
    const int subject = static_cast<int>(rng() % 40);
    const int view = static_cast<int>(rng() % 10);
    // Tracking follows the user in the poses of the training recording: all ten views train here.
    const net::SomBank set = test::training_set(*data, subject, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, rng);
    const net::SomBank detector = net::train_som(set, 64, {}, rng());
    const net::SomBank tracker = net::train_som(set, 8, {}, rng());
    for (int m = 0; m < moves; ++m) {
      const cv::Mat bg = test::background_crop(*data, kImage, rng);
      const cv::Point2d p(kFaceW + static_cast<double>(rng() % (kImage.width - 2 * kFaceW)),
                          kFaceH + static_cast<double>(rng() % (kImage.height - 2 * kFaceH)));
      const cv::Point d(static_cast<int>(rng() % 9) - 4, static_cast<int>(rng() % 9) - 4);
      cv::Mat before = bg.clone(), after = bg.clone();
      const auto& face = data->orl[static_cast<size_t>(subject)][static_cast<size_t>(view)];
      test::paste_orl(before, face, p, test::kFaceScale, 1.0);
      test::paste_orl(after, face, p + cv::Point2d(d), test::kFaceScale, 1.0);
      test::add_noise(before, 2.0, rng);
      test::add_noise(after, 2.0, rng);
      // Frame t is searched around the true centre; frame t+1 around frame t's result (no motion
      // prediction yet: the face moved by d from where it was).
      const SearchResult r0 = search.search(before, cv::Point(p), detector, tracker, 100.0);
      ASSERT_TRUE(r0.found);
      const SearchResult r1 = search.search(after, r0.position, detector, tracker, 100.0);
      ASSERT_TRUE(r1.found);
      const cv::Point moved = r1.position - r0.position;
      const int err = std::max(std::abs(moved.x - d.x), std::abs(moved.y - d.y));
      worst = std::max(worst, err);
      within1 += err <= 1;
      lost += err > 2 * kFaceH / 10;  // two detector steps: the face was lost, not just jittered
      ++total;
      EXPECT_LE(r1.detector_evaluations, 13u * 13u);
      EXPECT_LE(r1.tracker_evaluations, 7u * 9u);
    }
  }
  std::printf(
      "window search: %d of %d moved faces re-found moved by the same shift within 1 px, %d off by more than "
      "8 px (worst %d px)\n",
      within1, total, lost, worst);
  // Measured over 41 seeds: 74-80 of 80 within 1 px (79 most often); now and then a few jump by 5-8 px (the
  // detector's best moves to a neighbouring grid node where another of its 64 views fits), which the
  // tracker's median of four absorbs; none by more than two detector steps.
  EXPECT_GE(within1, total * 9 / 10);
  EXPECT_LE(lost, 1);
}

}  // namespace
}  // namespace headtrack::scan
