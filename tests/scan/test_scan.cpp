// The scans, the scorer, the background test and the window search on synthetic images.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "net/som_bank.hpp"
#include "scan/background_test.hpp"
#include "scan/detector_scan.hpp"
#include "scan/recognition_scan.hpp"
#include "scan/window_scorer.hpp"
#include "scan/window_search.hpp"
#include "support/test_support.hpp"

namespace headtrack::scan {
namespace {

constexpr int kW = 30;
constexpr int kH = 40;

// Smooth random texture: noise blurred over `blur` pixels.
cv::Mat texture(cv::Size size, double blur, std::mt19937_64& rng) {
  cv::Mat noise(size, CV_32FC1);
  std::normal_distribution<float> n(0.f, 1.f);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) noise.at<float>(y, x) = n(rng);
  cv::GaussianBlur(noise, noise, cv::Size(), blur);
  cv::normalize(noise, noise, 30, 220, cv::NORM_MINMAX);
  cv::Mat out;
  noise.convertTo(out, CV_8U);
  return out;
}

// A synthetic "face": a broad bright blob with darker eyes and mouth, to paste into a texture.
cv::Mat face_patch() {
  cv::Mat f(kH + 10, kW + 10, CV_8UC1, cv::Scalar(0));
  const cv::Point c(f.cols / 2, f.rows / 2);
  cv::ellipse(f, c, cv::Size(kW / 2 + 3, kH / 2 + 3), 0, 0, 360, cv::Scalar(200), cv::FILLED);
  cv::circle(f, c + cv::Point(-6, -6), 4, cv::Scalar(60), cv::FILLED);
  cv::circle(f, c + cv::Point(6, -6), 4, cv::Scalar(60), cv::FILLED);
  cv::ellipse(f, c + cv::Point(0, 10), cv::Size(8, 3), 0, 0, 360, cv::Scalar(90), cv::FILLED);
  cv::GaussianBlur(f, f, cv::Size(), 2.5);
  return f;
}

// Pastes the face so that the window centre is `centre` (the patch's mask is its nonzero part).
void paste_face(cv::Mat& img, cv::Point centre) {
  static const cv::Mat f = face_patch();
  const cv::Rect r(centre.x - f.cols / 2, centre.y - f.rows / 2, f.cols, f.rows);
  cv::Mat roi = img(r);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const int a = f.at<uint8_t>(y, x) > 100 ? 255 : f.at<uint8_t>(y, x) * 255 / 100;
      roi.at<uint8_t>(y, x) =
          static_cast<uint8_t>((roi.at<uint8_t>(y, x) * (255 - a) + f.at<uint8_t>(y, x) * a) / 255);
    }
}

net::SomBank face_bank(const WindowScorer& scorer, const cv::Mat& img, cv::Point centre) {
  net::SomBank bank(kW, kH);
  std::vector<uint8_t> v(bank.length());
  scorer.gather(img, centre, v.data());
  bank.push_back(v.data());
  return bank;
}

TEST(WindowScorer, CentresAndGather) {
  WindowScorer s(kW, kH);
  EXPECT_EQ(s.centres({320, 240}), cv::Rect(15, 20, 320 - kW + 1, 240 - kH + 1));
  EXPECT_TRUE(s.centres({kW - 1, 240}).empty());
  EXPECT_TRUE(s.valid({kW, kH}, {15, 20}));
  EXPECT_FALSE(s.valid({kW, kH}, {16, 20}));

  std::mt19937_64 rng(test::seed());
  const cv::Mat img = texture({100, 90}, 3, rng);
  const cv::Point c(41, 47);
  std::vector<uint8_t> got(s.length());
  s.gather(img, c, got.data());
  // The same pixels by the ellipse definition: centre of pixel inside the inscribed ellipse.
  std::vector<uint8_t> want;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double dx = (x + 0.5 - kW / 2.0) / (kW / 2.0), dy = (y + 0.5 - kH / 2.0) / (kH / 2.0);
      if (dx * dx + dy * dy <= 1.0) want.push_back(img.at<uint8_t>(c.y - kH / 2 + y, c.x - kW / 2 + x));
    }
  EXPECT_EQ(got, want);
  const net::SomBank bank = face_bank(s, img, c);
  EXPECT_EQ(s.score(img, c, bank).sad, 0u);
  EXPECT_GT(s.score(img, c + cv::Point(1, 0), bank).sad, 0u);
  EXPECT_EQ(s.evaluations(), 2u);
  EXPECT_THROW(s.check(img, net::SomBank(kW + 1, kH), "test"), std::invalid_argument);
}

TEST(RecognitionScan, FindsAPastedFaceLikeTheExhaustiveScan) {
  std::mt19937_64 rng(test::seed());
  RecognitionScan seeded(kW, kH, {200, 160});
  ExhaustiveScan exhaustive(kW, kH);
  WindowScorer scorer(kW, kH);
  const cv::Mat reference = [&] {
    cv::Mat img(160, 200, CV_8UC1, cv::Scalar(128));
    paste_face(img, {100, 80});
    return img;
  }();
  const net::SomBank bank = face_bank(scorer, reference, {100, 80});
  for (int t = 0; t < 20; ++t) {
    cv::Mat img = texture({200, 160}, 2.0, rng);
    const cv::Point p(kW + static_cast<int>(rng() % (200 - 2 * kW)),
                      kH + static_cast<int>(rng() % (160 - 2 * kH)));
    paste_face(img, p);
    const ScanResult a = seeded.scan(img, bank);
    const ScanResult b = exhaustive.scan(img, bank, 100.0);
    ASSERT_TRUE(a.found && b.found);
    EXPECT_EQ(b.position, p);
    EXPECT_EQ(a.position, b.position) << "trial " << t;
    EXPECT_EQ(a.sad, b.sad);
    EXPECT_EQ(b.evaluations, static_cast<uint64_t>((200 - kW + 1) * (160 - kH + 1)));
    EXPECT_LT(a.evaluations * 10, b.evaluations);
    EXPECT_DOUBLE_EQ(a.confidence, net::confidence_percent(a.sad, bank.length()));
    EXPECT_TRUE(seeded.tested(a.position));
    EXPECT_FALSE(seeded.local_maxima().empty());
    // The thesis's order (which misses this face now and then, see recognition_scan.hpp) tests every
    // one of its coarse grid centres.
    RecognitionParams thesis;
    thesis.order = SeedOrder::kThesis;
    const ScanResult c = seeded.scan(img, bank, thesis);
    EXPECT_TRUE(c.found);
    EXPECT_GE(c.sad, b.sad);
    const cv::Rect valid = scorer.centres(img.size());
    for (int y = valid.y; y < valid.br().y; y += 3 * offset_y(kH))
      for (int x = valid.x; x < valid.br().x; x += 3 * offset_x(kW)) ASSERT_TRUE(seeded.tested({x, y}));
    EXPECT_TRUE(seeded.tested(c.position));
    // The same scan again gives the same answer (flags of the last scan do not leak into the next).
    EXPECT_EQ(seeded.scan(img, bank).position, a.position);
  }
}

// A bank of `n` noisy variants of one window: vectors close to each other, as a trained bank's are.
net::SomBank variant_bank(const WindowScorer& scorer, const cv::Mat& img, cv::Point centre, int n,
                          std::mt19937_64& rng) {
  net::SomBank bank(kW, kH);
  std::vector<uint8_t> base(bank.length()), v(bank.length());
  scorer.gather(img, centre, base.data());
  std::normal_distribution<double> noise(0.0, 12.0);
  for (int i = 0; i < n; ++i) {
    for (size_t k = 0; k < v.size(); ++k) v[k] = cv::saturate_cast<uint8_t>(base[k] + noise(rng));
    bank.push_back(v.data());
  }
  return bank;
}

TEST(WindowScorer, WinnerBelowIsTheKernelWinnerUnderTheBound) {
  std::mt19937_64 rng(test::seed());
  WindowScorer scorer(kW, kH);
  const cv::Mat img = texture({160, 120}, 2.0, rng);
  const net::SomBank bank = variant_bank(scorer, img, {80, 60}, 40, rng);
  std::vector<uint8_t> q(bank.length());
  int under = 0;
  for (int t = 0; t < 60; ++t) {
    // Windows near the bank's (small SADs, close together) and far from it.
    const cv::Point c(kW / 2 + static_cast<int>(rng() % (160 - kW)),
                      kH / 2 + static_cast<int>(rng() % (120 - kH)));
    scorer.gather(img, t % 3 == 0 ? cv::Point(80, 60) : c, q.data());
    const kernels::Winner want = bank.winner(q.data(), scorer.kernels());
    ASSERT_NE(want.index, UINT32_MAX);
    for (uint32_t bound : {0u, want.sad / 2, want.sad, want.sad + 1, want.sad * 2, UINT32_MAX}) {
      const kernels::Winner got = scorer.winner_below(q.data(), bank, bound);
      if (want.sad < bound) {
        EXPECT_EQ(got, want) << "trial " << t << " bound " << bound;
        ++under;
      } else {
        // A lower bound on the winner's SAD, at or over the bound.
        EXPECT_EQ(got.index, UINT32_MAX) << "trial " << t << " bound " << bound;
        EXPECT_GE(got.sad, bound);
        EXPECT_LE(got.sad, want.sad);
      }
    }
  }
  EXPECT_GT(under, 60);
  // Ties go to the lowest index, as in the kernel: a bank of two equal vectors.
  net::SomBank twins(kW, kH);
  scorer.gather(img, {50, 50}, q.data());
  twins.push_back(q.data());
  twins.push_back(q.data());
  scorer.gather(img, {52, 51}, q.data());
  const kernels::Winner w = scorer.winner_below(q.data(), twins, UINT32_MAX - 1);
  EXPECT_EQ(w.index, 0u);
  EXPECT_EQ(w, twins.winner(q.data(), scorer.kernels()));
}

TEST(RecognitionScan, BoundedScanFindsWhatTheUnboundedOneFinds) {
  std::mt19937_64 rng(test::seed());
  RecognitionScan scan(kW, kH, {200, 160});
  WindowScorer scorer(kW, kH);
  cv::Mat reference(160, 200, CV_8UC1, cv::Scalar(128));
  paste_face(reference, {100, 80});
  const net::SomBank bank = variant_bank(scorer, reference, {100, 80}, 24, rng);
  RecognitionParams unbounded;
  unbounded.order = SeedOrder::kBestFirst;
  unbounded.bounded = false;
  uint64_t evaluations = 0, evaluations_unbounded = 0;
  for (int t = 0; t < 12; ++t) {
    cv::Mat img = texture({200, 160}, 2.0, rng);
    paste_face(
        img, {kW + static_cast<int>(rng() % (200 - 2 * kW)), kH + static_cast<int>(rng() % (160 - 2 * kH))});
    for (double blur : {1.0, 0.0}) {
      RecognitionParams p;
      p.order = SeedOrder::kBestFirst;
      p.coarse_blur = blur;
      unbounded.coarse_blur = blur;
      const ScanResult b = scan.scan(img, bank, unbounded);
      const std::vector<cv::Point> maxima_b = scan.local_maxima();
      const ScanStats stats_b = scan.stats();
      const ScanResult a = scan.scan(img, bank, p);
      EXPECT_EQ(a.position, b.position) << "trial " << t << " blur " << blur;
      EXPECT_EQ(a.sad, b.sad);
      EXPECT_EQ(a.index, b.index);
      EXPECT_EQ(a.found, b.found);
      EXPECT_EQ(scan.local_maxima(), maxima_b);
      // The bounds change what an evaluation reads of the bank, never which centres are scored.
      EXPECT_EQ(scan.stats().coarse, stats_b.coarse);
      EXPECT_EQ(scan.stats().climb, stats_b.climb);
      EXPECT_EQ(scan.stats().refine, stats_b.refine);
      EXPECT_EQ(a.evaluations, scan.stats().coarse + scan.stats().climb + scan.stats().refine);
      evaluations += a.evaluations;
      evaluations_unbounded += b.evaluations;
    }
  }
  EXPECT_GT(evaluations_unbounded, 0u);
  EXPECT_EQ(evaluations, evaluations_unbounded);
}

// The screened scan (the default) against the exhaustive scan and the previous default on the same
// pasted faces; a hint (the tracker's last known face) is descended from as well.
TEST(RecognitionScan, ScreenedScanFindsWhatTheExhaustiveScanFindsAndTakesAHint) {
  std::mt19937_64 rng(test::seed());
  RecognitionScan scan(kW, kH, {200, 160});
  ExhaustiveScan exhaustive(kW, kH);
  WindowScorer scorer(kW, kH);
  cv::Mat reference(160, 200, CV_8UC1, cv::Scalar(128));
  paste_face(reference, {100, 80});
  const net::SomBank bank = face_bank(scorer, reference, {100, 80});
  RecognitionParams screened;
  screened.order = SeedOrder::kScreened;
  for (int t = 0; t < 20; ++t) {
    cv::Mat img = texture({200, 160}, 2.0, rng);
    const cv::Point p(kW + static_cast<int>(rng() % (200 - 2 * kW)),
                      kH + static_cast<int>(rng() % (160 - 2 * kH)));
    paste_face(img, p);
    const ScanResult b = exhaustive.scan(img, bank, 100.0);
    const ScanResult a = scan.scan(img, bank, screened);
    ASSERT_TRUE(a.found);
    EXPECT_EQ(a.position, b.position) << "trial " << t;
    EXPECT_EQ(a.sad, b.sad);
    EXPECT_EQ(a.index, b.index);
    EXPECT_LT(a.evaluations * 20, b.evaluations);
    EXPECT_GT(scan.stats().coarse, 0u);  // screening windows
    // The bounds only let the kernel stop early: the same window without them.
    RecognitionParams unbounded = screened;
    unbounded.bounded = false;
    const ScanResult u = scan.scan(img, bank, unbounded);
    EXPECT_EQ(u.position, a.position);
    EXPECT_EQ(u.sad, a.sad);
    EXPECT_EQ(u.index, a.index);
    // The hint is scored at full resolution (whatever the screening thought of it).
    RecognitionParams hinted = screened;
    hinted.hint = {kW, kH};
    const ScanResult c = scan.scan(img, bank, hinted);
    EXPECT_TRUE(scan.tested(hinted.hint));
    EXPECT_EQ(c.position, b.position);
  }
}

TEST(RecognitionScan, ThresholdAndEmptyCases) {
  std::mt19937_64 rng(test::seed());
  RecognitionScan seeded(kW, kH, {120, 100});
  ExhaustiveScan exhaustive(kW, kH);
  WindowScorer scorer(kW, kH);
  cv::Mat img = texture({120, 100}, 2.0, rng);
  cv::Mat face(100, 120, CV_8UC1, cv::Scalar(128));
  paste_face(face, {60, 50});
  const net::SomBank bank = face_bank(scorer, face, {60, 50});
  // No window is a perfect match: a 0 % threshold finds nothing, but still reports the work done.
  for (SeedOrder order : {SeedOrder::kThesis, SeedOrder::kBestFirst, SeedOrder::kScreened}) {
    RecognitionParams strict;
    strict.threshold_percent = 0.0;
    strict.order = order;
    const ScanResult none = seeded.scan(img, bank, strict);
    EXPECT_FALSE(none.found);
    EXPECT_GT(none.evaluations, 0u);
    // The thesis's order climbs only from seeds under the threshold: none here.
    if (order == SeedOrder::kThesis) {
      EXPECT_TRUE(seeded.local_maxima().empty());
    }
  }
  EXPECT_FALSE(exhaustive.scan(img, bank, 0.0).found);
  // With the face in, a threshold above its coarse samples finds it exactly.
  paste_face(img, {55, 52});
  const ScanResult b = exhaustive.scan(img, bank);
  RecognitionParams loose;
  loose.threshold_percent = 20.0;
  const ScanResult a = seeded.scan(img, bank, loose);
  EXPECT_TRUE(a.found);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.sad, 0u);
  // Too small an image: nothing to scan.
  const ScanResult tiny = seeded.scan(img(cv::Rect(0, 0, kW - 1, kH)), bank);
  EXPECT_FALSE(tiny.found);
  EXPECT_EQ(tiny.evaluations, 0u);
  // A larger image than announced still works.
  cv::Mat big = texture({260, 200}, 2.0, rng);
  paste_face(big, {200, 150});
  EXPECT_EQ(seeded.scan(big, bank).position, exhaustive.scan(big, bank, 100.0).position);
  EXPECT_THROW(seeded.scan(img, net::SomBank(kW, kH + 2)), std::invalid_argument);
}

TEST(BackgroundTest, RejectsTheSnapshotAndAcceptsTheFace) {
  std::mt19937_64 rng(test::seed());
  const cv::Mat snapshot = texture({160, 120}, 2.0, rng);
  WindowScorer scorer(kW, kH);
  cv::Mat face(120, 160, CV_8UC1, cv::Scalar(128));
  paste_face(face, {80, 60});
  const net::SomBank recognizer = face_bank(scorer, face, {80, 60});
  BackgroundTest test(snapshot, kW, kH);
  // Every window of the snapshot is rejected, even with a perfect recognizer score.
  const cv::Rect valid = scorer.centres(snapshot.size());
  for (int y = valid.y; y < valid.br().y; y += 7)
    for (int x = valid.x; x < valid.br().x; x += 5) {
      const uint32_t rec = scorer.score(snapshot, {x, y}, recognizer).sad;
      ASSERT_FALSE(test.is_face(snapshot, {x, y}, rec));
      ASSERT_FALSE(test.is_face(snapshot, {x, y}, 0));
    }
  // With the face in view, its window passes; a window far from it does not.
  cv::Mat scene = snapshot.clone();
  paste_face(scene, {50, 60});
  EXPECT_TRUE(test.is_face(scene, {50, 60}, scorer.score(scene, {50, 60}, recognizer).sad));
  EXPECT_FALSE(test.is_face(scene, {130, 60}, scorer.score(scene, {130, 60}, recognizer).sad));
  EXPECT_THROW(test.background_sad(scene(cv::Rect(0, 0, 100, 100)), {50, 50}), std::invalid_argument);
}

TEST(WindowSearch, RefindsAFaceMovedByAFewPixels) {
  std::mt19937_64 rng(test::seed());
  WindowSearch search(kW, kH);
  WindowScorer scorer(kW, kH);
  cv::Mat face(120, 160, CV_8UC1, cv::Scalar(128));
  paste_face(face, {80, 60});
  const net::SomBank detector = face_bank(scorer, face, {80, 60});
  const net::SomBank tracker = detector;
  for (int t = 0; t < 30; ++t) {
    cv::Mat img = texture({200, 160}, 2.0, rng);
    const cv::Point p(60 + static_cast<int>(rng() % 80), 50 + static_cast<int>(rng() % 60));
    const cv::Point d(static_cast<int>(rng() % 11) - 5, static_cast<int>(rng() % 11) - 5);
    paste_face(img, p + d);
    const SearchResult r = search.search(img, p, detector, tracker, 100.0);
    ASSERT_TRUE(r.found);
    EXPECT_EQ(r.position, p + d) << "trial " << t;
    EXPECT_EQ(r.tracker_sad, 0u);
    EXPECT_EQ(r.detector_evaluations, 11u * 11u);  // +-15 every 3, +-20 every 4
    EXPECT_LE(r.tracker_evaluations, 7u * 9u);
  }
  // Nothing like the face in the window: below the detection threshold, not found.
  const cv::Mat empty = texture({200, 160}, 2.0, rng);
  EXPECT_FALSE(search.search(empty, {100, 80}, detector, tracker, 2.0).found);
  // A prediction near the border only tests centres inside the image.
  cv::Mat img = texture({200, 160}, 2.0, rng);
  paste_face(img, {20, 25});
  const SearchResult r = search.search(img, {20, 25}, detector, tracker, 100.0);
  EXPECT_TRUE(r.found);
  EXPECT_EQ(r.position, cv::Point(20, 25));
}

// The search as the thesis states it: every detector centre scored in full in raster order (the first
// of equal SADs kept), then every tracker position, the detector's best first.
SearchResult reference_search(WindowScorer& scorer, const cv::Mat& img, cv::Point predicted,
                              const net::SomBank& detector, const net::SomBank& tracker, double threshold) {
  SearchResult r;
  const cv::Rect valid = scorer.centres(img.size());
  const int xo = offset_x(kW), yo = offset_y(kH);
  kernels::Winner best;
  for (int j = -((kH / 2) / yo); j <= (kH / 2) / yo; ++j)
    for (int i = -((kW / 2) / xo); i <= (kW / 2) / xo; ++i) {
      const cv::Point p{predicted.x + i * xo, predicted.y + j * yo};
      if (!valid.contains(p)) continue;
      const kernels::Winner w = scorer.score(img, p, detector);
      if (w.sad < best.sad) {
        best = w;
        r.detected = p;
      }
    }
  r.detector_sad = best.sad;
  r.found = r.detected.x >= 0 && best.sad <= net::sad_for_confidence(threshold, scorer.length());
  if (!r.found) return r;
  kernels::Winner tbest = scorer.score(img, r.detected, tracker);
  r.position = r.detected;
  for (int dy = -yo; dy <= yo; ++dy)
    for (int dx = -xo; dx <= xo; ++dx) {
      const cv::Point q{r.detected.x + dx, r.detected.y + dy};
      if ((dx == 0 && dy == 0) || !valid.contains(q)) continue;
      const kernels::Winner w = scorer.score(img, q, tracker);
      if (w.sad < tbest.sad) {
        tbest = w;
        r.position = q;
      }
    }
  r.tracker_sad = tbest.sad;
  return r;
}

TEST(WindowSearch, BoundedSearchEqualsTheFullRasterSearchTiesIncluded) {
  std::mt19937_64 rng(test::seed());
  WindowSearch search(kW, kH);
  WindowScorer scorer(kW, kH);
  cv::Mat face(120, 160, CV_8UC1, cv::Scalar(128));
  paste_face(face, {80, 60});
  const net::SomBank detector = variant_bank(scorer, face, {80, 60}, 16, rng);
  const net::SomBank tracker = variant_bank(scorer, face, {80, 60}, 8, rng);
  const int xo = offset_x(kW), yo = offset_y(kH);
  for (int t = 0; t < 40; ++t) {
    cv::Mat img = texture({200, 160}, 2.0, rng);
    const cv::Point p(40 + static_cast<int>(rng() % 120), 40 + static_cast<int>(rng() % 80));
    if (t % 4 != 3)
      paste_face(img, p + cv::Point(static_cast<int>(rng() % 13) - 6, static_cast<int>(rng() % 13) - 6));
    if (t % 4 == 1) img.setTo(cv::Scalar(100));  // every centre ties: the first in raster order wins
    if (t % 4 == 2) {
      // Flat but for one face after the prediction in raster order: the centres before it tie.
      img.setTo(cv::Scalar(128));
      paste_face(img, p + cv::Point(2 * xo, 2 * yo));
    }
    cv::Point second(-1, -1);
    if (t % 8 == 4) {
      // Two equal faces side by side on the detector grid, the first in raster order in a later part
      // than the other's (row r of the grid from the top is part r mod kParts): the parts combine by
      // raster order, not by part.
      const int ky = (kH / 2) / yo;
      int down = 1;
      while ((ky + down) % WindowSearch::kParts >= ky % WindowSearch::kParts) ++down;
      ASSERT_LE(down, ky);
      img.setTo(cv::Scalar(128));
      const cv::Point first = p + cv::Point(kW / 2, 0);
      second = p + cv::Point(-kW / 2, down * yo);
      paste_face(img, first);
      // The same window pixels at the second centre (the two windows do not overlap).
      img(cv::Rect(first.x - kW / 2, first.y - kH / 2, kW, kH))
          .copyTo(img(cv::Rect(second.x - kW / 2, second.y - kH / 2, kW, kH)));
    }
    const SearchResult want = reference_search(scorer, img, p, detector, tracker, 100.0);
    const SearchResult got = search.search(img, p, detector, tracker, 100.0);
    // The parts run backwards, and on threads of their own: the same result and the same work.
    const SearchResult backwards =
        search.search(img, p, detector, tracker, 100.0, [](int n, const std::function<void(int)>& task) {
          for (int i = n - 1; i >= 0; --i) task(i);
        });
    const SearchResult threaded =
        search.search(img, p, detector, tracker, 100.0, [](int n, const std::function<void(int)>& task) {
          std::vector<std::thread> threads;
          for (int i = 0; i < n; ++i) threads.emplace_back(task, i);
          for (std::thread& th : threads) th.join();
        });
    for (const SearchResult* g : {&got, &backwards, &threaded}) {
      ASSERT_EQ(g->found, want.found) << "trial " << t;
      EXPECT_EQ(g->detected, want.detected) << "trial " << t;
      EXPECT_EQ(g->detector_sad, want.detector_sad) << "trial " << t;
      EXPECT_EQ(g->detector_evaluations, got.detector_evaluations) << "trial " << t;
      if (!want.found) continue;
      EXPECT_EQ(g->position, want.position) << "trial " << t;
      EXPECT_EQ(g->tracker_sad, want.tracker_sad) << "trial " << t;
      EXPECT_EQ(g->tracker_evaluations, got.tracker_evaluations) << "trial " << t;
    }
    if (t % 8 == 4) {
      EXPECT_EQ(want.detected, p + cv::Point(kW / 2, 0)) << "trial " << t;
      EXPECT_EQ(want.detector_sad, scorer.score(img, second, detector).sad) << "trial " << t;  // a tie
    }
  }
}

// Detector-only mode (thesis 5.3.3): every pasted face is found at its place, once, and nothing of a
// textured background is at or under the threshold.
TEST(AllMaximaScan, MarksEveryFaceOnceAndNothingElse) {
  std::mt19937_64 rng(test::seed());
  WindowScorer scorer(kW, kH);
  cv::Mat face(120, 160, CV_8UC1, cv::Scalar(128));
  paste_face(face, {80, 60});
  const net::SomBank detector = face_bank(scorer, face, {80, 60});
  AllMaximaScan scan(kW, kH);
  const double kThreshold = 8.0;  // the grid's nearest centre to a face is up to 1.5, 2 px off it
  for (int t = 0; t < 10; ++t) {
    cv::Mat img = texture({320, 240}, 2.0, rng);
    std::vector<cv::Point> faces;
    for (int k = 0; k < 4; ++k) {
      // One face per quadrant, anywhere inside it.
      const cv::Point p(20 + (k % 2) * 160 + static_cast<int>(rng() % 120),
                        25 + (k / 2) * 120 + static_cast<int>(rng() % 70));
      paste_face(img, p);
      faces.push_back(p);
    }
    const auto& found = scan.scan(img, detector, kThreshold);
    std::string where;
    for (const FaceWindow& f : found)
      where += " (" + std::to_string(f.centre.x) + "," + std::to_string(f.centre.y) + " " +
               std::to_string(f.confidence) + "%)";
    std::string truth;
    for (const cv::Point& p : faces) truth += " (" + std::to_string(p.x) + "," + std::to_string(p.y) + ")";
    ASSERT_EQ(found.size(), faces.size()) << "trial " << t << ": found" << where << ", faces at" << truth;
    for (const cv::Point& p : faces) {
      const bool hit = std::any_of(found.begin(), found.end(),
                                   [&](const FaceWindow& f) { return f.centre == p && f.sad == 0; });
      EXPECT_TRUE(hit) << "trial " << t << ": no exact window at " << p;
    }
  }
  EXPECT_TRUE(scan.scan(texture({320, 240}, 2.0, rng), detector, kThreshold).empty());
  EXPECT_TRUE(scan.scan(cv::Mat(20, 20, CV_8UC1, cv::Scalar(0)), detector, 100.0).empty());
}

}  // namespace
}  // namespace headtrack::scan
