// The modified LAMSTAR detector of thesis chapter 6 (stages/lamstar).
//   - the window layout and the pre-processing (ellipse mask, linear correction, equalization);
//   - training is deterministic for a seed (and the same at every kernel level);
//   - a detector trained on one face (ORL, six views, jittered as a training recording is) and its
//     background snapshot finds that face's unseen views in new places and rejects background patches;
//   - the model file round-trips, and a missing, truncated, corrupt or foreign file is refused naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "headtrack/kernels/ellipse.hpp"
#include "io/frame_source.hpp"
#include "lamstar/model.hpp"
#include "lamstar/scan.hpp"
#include "scan/face_scenes.hpp"
#include "support/test_support.hpp"

namespace headtrack::lamstar {
namespace {
namespace fs = std::filesystem;

// --- layout and pre-processing ---------------------------------------------------------------------------

TEST(LamstarLayout, StripsCoverTheEllipseOnceInOrder) {
  for (const cv::Size s : {cv::Size(64, 85), cv::Size(36, 48), cv::Size(32, 42), cv::Size(20, 26)}) {
    const WindowLayout l(s.width, s.height);
    EXPECT_EQ(l.pixels(), kernels::span_pixels(kernels::ellipse_spans(s.width, s.height)));
    ASSERT_EQ(l.strips(), kStrips);
    size_t total = 0;
    for (size_t i = 0; i < l.strips(); ++i) {
      EXPECT_GT(l.strip_length(i), 0u) << face_strips()[i].name;
      EXPECT_EQ(l.strip_offset(i), total);
      total += l.strip_length(i);
    }
    EXPECT_EQ(total, l.pixels());
    // Every pixel once: the (x, y) pairs are distinct and the doubled coordinates sum to zero.
    std::set<std::pair<int, int>> seen;
    long sx = 0, sy = 0;
    for (size_t i = 0; i < l.pixels(); ++i) {
      seen.insert({l.x2()[i], l.y2()[i]});
      sx += l.x2()[i];
      sy += l.y2()[i];
    }
    EXPECT_EQ(seen.size(), l.pixels());
    EXPECT_EQ(sx, 0);
    EXPECT_EQ(sy, 0);
  }
  EXPECT_THROW(WindowLayout(4, 40), std::invalid_argument);
}

cv::Mat textured(cv::Size s, std::mt19937_64& rng, int lo, int hi) {
  cv::Mat m(s, CV_8UC1);
  cv::randu(m, lo, hi);
  cv::GaussianBlur(m, m, cv::Size(5, 5), 1.2);
  (void)rng;
  return m;
}

double strip_cosine(const Preprocessor& a, const std::vector<int16_t>& b, size_t s) {
  const WindowLayout& l = a.layout();
  double dot = 0, nb = 0;
  for (size_t i = l.strip_offset(s); i < l.strip_offset(s) + l.strip_length(s); ++i) {
    dot += static_cast<double>(a.query()[i]) * b[i];
    nb += static_cast<double>(b[i]) * b[i];
  }
  return dot / (a.norms()[s] * std::sqrt(nb));
}

// A brightness gradient across the window (side light) and a change of gain and offset leave the
// pre-processed window (nearly) unchanged: the plane is removed, equalization undoes the gain.
TEST(LamstarPreprocess, RemovesGradientsAndGain) {
  std::mt19937_64 rng(test::seed());
  const WindowLayout layout(64, 85);
  Preprocessor pre(layout);
  cv::setRNGSeed(static_cast<int>(rng() & 0x7fffffff));
  const cv::Mat base = textured({64, 85}, rng, 70, 160);
  pre.process(base, {0, 0});
  const std::vector<int16_t> want(pre.query(), pre.query() + layout.pixels());
  for (int c = 0; c < 4; ++c) EXPECT_GT(pre.norms()[static_cast<size_t>(c)], 0);

  cv::Mat ramp(base.size(), CV_8UC1), gain;
  for (int y = 0; y < base.rows; ++y)
    for (int x = 0; x < base.cols; ++x)
      ramp.at<uint8_t>(y, x) = static_cast<uint8_t>(base.at<uint8_t>(y, x) + (x * 40) / 64 + (y * 30) / 85);
  base.convertTo(gain, CV_8UC1, 1.5, -40);
  for (const cv::Mat* m : {&ramp, &gain}) {
    pre.process(*m, {0, 0});
    for (size_t s = 0; s < layout.strips(); ++s)
      EXPECT_GT(strip_cosine(pre, want, s), 0.97) << (m == &ramp ? "gradient" : "gain") << ", strip " << s;
  }
  // Values in [-255, 255], odd: 2e - 255.
  for (size_t i = 0; i < layout.pixels(); ++i) {
    EXPECT_LE(std::abs(pre.query()[i]), 255);
    EXPECT_NE(pre.query()[i] % 2, 0);
  }
  // No contrast after the correction: nothing to match.
  const cv::Mat flat(85, 64, CV_8UC1, cv::Scalar(100));
  pre.process(flat, {0, 0});
  for (double n : pre.norms()) EXPECT_EQ(n, 0.0);
  cv::Mat plane(85, 64, CV_8UC1);
  for (int y = 0; y < 85; ++y)
    for (int x = 0; x < 64; ++x) plane.at<uint8_t>(y, x) = static_cast<uint8_t>(60 + 2 * x);
  pre.process(plane, {0, 0});
  for (double n : pre.norms()) EXPECT_EQ(n, 0.0) << "a pure gradient has no contrast left";
  EXPECT_THROW(pre.process(flat, {1, 0}), std::invalid_argument);
}

// --- training and detection on real faces ----------------------------------------------------------------

const test::FaceData* face_data() {
  static const std::optional<test::FaceData> d = [] {
    const auto dir = test::data_dir();
    return dir ? test::load_face_data(*dir) : std::nullopt;
  }();
  return d ? &*d : nullptr;
}

const cv::Size kImage(320, 240);
const cv::Size kFace(test::kFaceW, test::kFaceH);

struct Material {
  int subject = 0;
  cv::Mat background;
  cv::Point train_centre;
};

// A "training recording" of one ORL subject: 96 frames of views 0-5 at one place in front of one
// background, +-2 px, +-3 % scale, +-5 % gain, sensor noise; the background snapshot without the face.
Material material(const test::FaceData& data, std::mt19937_64& rng) {
  Material m;
  m.subject = static_cast<int>(rng() % data.orl.size());
  m.background = test::background_crop(data, kImage, rng);
  m.train_centre = {100 + static_cast<int>(rng() % 120), 70 + static_cast<int>(rng() % 100)};
  return m;
}

void add_training(Trainer& t, const test::FaceData& data, const Material& m, std::mt19937_64 rng,
                  int frames = 96) {
  std::uniform_real_distribution<double> j(-2, 2), sc(0.97, 1.03), g(0.95, 1.05);
  for (int f = 0; f < frames; ++f) {
    cv::Mat frame = m.background.clone();
    const cv::Point2d c(m.train_centre.x + j(rng), m.train_centre.y + j(rng));
    test::paste_orl(frame, data.orl[static_cast<size_t>(m.subject)][static_cast<size_t>(f % 6)], c,
                    test::kFaceScale * sc(rng), g(rng));
    test::add_noise(frame, 2.0, rng);
    t.add_face(frame, m.train_centre);  // the window where the face should be: off by the jitter
  }
  cv::Mat snap = m.background.clone();
  test::add_noise(snap, 2.0, rng);
  t.add_background(snap);
}

std::string model_bytes(const Model& m, const fs::path& file) {
  save_model(file, m);
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

LamstarParams small_params(uint64_t seed) {
  LamstarParams p;
  p.window = {32, 42};  // a quarter of the thesis's window: the same network, four times faster
  p.seed = seed;
  return p;
}

TEST(LamstarTraining, DeterministicForASeedAtEveryKernelLevel) {
  const test::FaceData* data = face_data();
  if (data == nullptr) GTEST_SKIP() << test::data_dir_hint();
  std::mt19937_64 rng(test::seed());
  const Material m = material(*data, rng);
  test::TempDir dir;
  std::string first;
  for (int run = 0; run < 3; ++run) {
    const kernels::Table& k = run == 2 ? kernels::table_for(kernels::CpuLevel::kScalar) : kernels::active();
    Trainer t(kFace, small_params(7), k);
    add_training(t, *data, m, rng);  // the same frames each run (rng copied)
    const std::string bytes = model_bytes(t.train(), dir.path() / "m.bin");
    if (run == 0) {
      first = bytes;
    } else {
      EXPECT_EQ(bytes, first) << (run == 1 ? "a second training with the same seed" : "the scalar kernels");
    }
  }
  Trainer t(kFace, small_params(8));
  add_training(t, *data, m, rng);
  EXPECT_NE(model_bytes(t.train(), dir.path() / "m.bin"), first)
      << "another seed, another presentation order";
}

struct Trained {
  Material material;
  Model model;
  TrainingReport report;
};

Trained train(const test::FaceData& data, std::mt19937_64& rng, const LamstarParams& p) {
  Material m = material(data, rng);
  Trainer t(kFace, p);
  add_training(t, data, m, rng);
  TrainingReport r;
  Model model = t.train(&r);
  return {std::move(m), std::move(model), r};
}

// Three people, each trained alone in front of a background of their own. The rates vary with the
// person and the background (one alone: trained views 8-18 of 18, unseen views 0-16 of 16), so the bounds
// are on the three together; seen over 12 runs (6 seeds, both windows): trained views 47-54 of 54, unseen
// views 26-48 of 48, training faces under the threshold 4-22 %. Windows above the threshold besides the
// face (in 102 scenes) and in the three empty scenes, over 24 runs (seeds 1-12, both windows): 2-122 and
// 0-4 (the small window: one person's background alone gave up to 2 and up to 88); the bounds of 1 per
// empty scene and 1 per scene each failed for some seeds.
void finds_face_and_rejects_background(const LamstarParams& params) {
  const test::FaceData* data = face_data();
  if (data == nullptr) GTEST_SKIP() << test::data_dir_hint();
  std::mt19937_64 rng(test::seed());
  int trained = 0, unseen = 0, stray = 0, scenes = 0, rejected = 0, patches = 0, in_empty = 0;
  size_t faces = 0, missed = 0;
  for (int person = 0; person < 3; ++person) {
    const Trained tr = train(*data, rng, params);
    const TrainingReport& r = tr.report;
    std::printf("window %dx%d, subject %d: %zu faces, %zu background windows; neurons", params.window.width,
                params.window.height, tr.material.subject + 1, r.faces, r.backgrounds);
    for (size_t n : r.neurons) std::printf(" %zu", n);
    std::printf("; training margins face median %.3f min %.3f, background median %.3f max %.3f; %.2f s\n",
                r.face_margin_median, r.face_margin_min, r.background_margin_median, r.background_margin_max,
                r.seconds);
    EXPECT_EQ(r.threshold, tr.model.params().threshold);
    EXPECT_EQ(r.backgrounds_taken, 0u);
    faces += r.faces;
    missed += r.faces_missed;
    for (size_t n : r.neurons) {
      EXPECT_GE(n, 2u);
      EXPECT_LE(n, static_cast<size_t>(params.max_neurons));
    }
    // The trained face anywhere in the same scene: its six training views (at new places, without the
    // training's jitter), and its four unseen views (other poses and expressions: a harder test, which
    // the thesis's training avoids by having the user run through the poses).
    LevelScan scan(tr.model);
    std::uniform_real_distribution<double> ux(kFace.width, kImage.width - kFace.width),
        uy(kFace.height, kImage.height - kFace.height);
    const auto found_in = [&](int view) {
      cv::Mat frame = tr.material.background.clone();
      const cv::Point2d c(ux(rng), uy(rng));
      test::paste_orl(frame, data->orl[static_cast<size_t>(tr.material.subject)][static_cast<size_t>(view)],
                      c, test::kFaceScale, 1.0);
      test::add_noise(frame, 2.0, rng);
      const auto& hits = scan.scan(frame, {});
      const bool ok = !hits.empty() && std::abs(hits[0].centre.x - c.x) <= kFace.width / 5.0 &&
                      std::abs(hits[0].centre.y - c.y) <= kFace.height / 5.0;
      stray += static_cast<int>(hits.size()) - (ok ? 1 : 0);
      ++scenes;
      return ok;
    };
    int t = 0, u = 0;
    for (int k = 0; k < 18; ++k) t += found_in(k % 6);
    for (int k = 0; k < 16; ++k) u += found_in(6 + k % 4);
    std::printf("  found %d of 18 trained views and %d of 16 unseen views in new places\n", t, u);
    trained += t;
    unseen += u;

    // The background alone, with fresh noise: random off-grid windows rejected, hardly a face anywhere.
    cv::Mat empty = tr.material.background.clone();
    test::add_noise(empty, 2.0, rng);
    in_empty += static_cast<int>(scan.scan(empty, {std::nullopt, -1}).size());
    const cv::Rect centres = tr.model.centres(kImage);
    for (int i = 0; i < 200; ++i, ++patches) {
      const cv::Point p(centres.x + static_cast<int>(rng() % static_cast<uint64_t>(centres.width)),
                        centres.y + static_cast<int>(rng() % static_cast<uint64_t>(centres.height)));
      rejected += !scan.evaluate(empty, p).is_face(tr.model.params().threshold);
    }
  }
  std::printf(
      "all three: %d of 54 trained views, %d of 48 unseen views, %d other windows above the threshold in "
      "%d scenes and %d in the 3 empty ones, %d of %d background patches rejected, %zu of %zu training "
      "faces under the threshold\n",
      trained, unseen, stray, scenes, in_empty, rejected, patches, missed, faces);
  EXPECT_GE(trained, 54 / 2);
  EXPECT_GE(unseen, 48 / 10);
  EXPECT_LE(stray, 2 * scenes);
  EXPECT_LE(in_empty, 6) << "faces found in the three empty scenes";
  EXPECT_GE(rejected, patches * 99 / 100);
  EXPECT_LE(missed, faces / 2);
}

TEST(LamstarDetector, FindsTheTrainedFaceAndRejectsBackgroundPatches) {
  finds_face_and_rejects_background(small_params(test::seed()));
}

TEST(LamstarDetector, FindsTheTrainedFaceAtTheThesisWindow) {
  LamstarParams p;  // 64 x 85
  p.seed = test::seed();
  finds_face_and_rejects_background(p);
}

// --- the model file --------------------------------------------------------------------------------------

std::string error_loading(const fs::path& file) {
  try {
    load_model(file);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LamstarModelFile, RoundTripsAndRefusesBadFilesNamingThem) {
  const test::FaceData* data = face_data();
  if (data == nullptr) GTEST_SKIP() << test::data_dir_hint();
  std::mt19937_64 rng(test::seed());
  const Trained tr = train(*data, rng, small_params(3));
  test::TempDir dir;
  const fs::path file = dir.path() / "left_lamstar.bin";
  const std::string bytes = model_bytes(tr.model, file);
  const Model back = load_model(file);
  EXPECT_EQ(model_bytes(back, dir.path() / "again.bin"), bytes);
  LevelScan a(tr.model), b(back);
  cv::Mat frame = tr.material.background.clone();
  test::paste_orl(frame, data->orl[static_cast<size_t>(tr.material.subject)][7], tr.material.train_centre,
                  test::kFaceScale, 1.0);
  for (const cv::Point p : {tr.material.train_centre, cv::Point(60, 60)})
    EXPECT_EQ(a.evaluate(frame, p).margin, b.evaluate(frame, p).margin);

  const auto write = [&](const std::string& name, const std::string& content) {
    fs::path f = dir.path() / name;
    std::ofstream(f, std::ios::binary) << content;
    return f;
  };
  std::string e = error_loading(dir.path() / "none.bin");
  EXPECT_NE(e.find("none.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  for (const size_t cut : {size_t{0}, size_t{5}, size_t{12}, size_t{100}, bytes.size() / 2, bytes.size() - 9,
                           bytes.size() - 1}) {
    const fs::path f = write("cut" + std::to_string(cut) + ".bin", bytes.substr(0, cut));
    e = error_loading(f);
    EXPECT_NE(e.find(f.string()), std::string::npos) << "cut at " << cut << ": " << e;
    EXPECT_TRUE(e.find("truncated") != std::string::npos ||
                e.find("not a LAMSTAR model") != std::string::npos || e.find("checksum") != std::string::npos)
        << "cut at " << cut << ": " << e;
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 3] = static_cast<char>(flipped[bytes.size() / 3] ^ 0x10);
  e = error_loading(write("flipped.bin", flipped));
  EXPECT_NE(e.find("flipped.bin"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());
  std::string version = bytes;
  version[8] = 9;
  e = error_loading(write("version.bin", version));
  EXPECT_NE(e.find("version 9"), std::string::npos) << e;
  e = error_loading(write("text.bin", "%YAML:1.0\nface: [36, 48]\n"));
  EXPECT_NE(e.find("not a LAMSTAR model"), std::string::npos) << e;
  e = error_loading(write("longer.bin", bytes + "x"));
  EXPECT_NE(e.find("longer.bin"), std::string::npos) << e;
}

}  // namespace
}  // namespace headtrack::lamstar
