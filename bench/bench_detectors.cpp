// Detector-only mode (thesis 5.3.3) against OpenCV's Haar and LBP cascades and YuNet, in one run
// (issue 18). The thesis trained its detector network on thirty people one after the other without
// re-initializing it, scanned whole frames marking every local maximum over the threshold, and counted
// true positives, false positives and false negatives on a video with 150 faces (Table 5.1) and on
// one-face videos (Table 5.2).
//
//   bench_detectors [--results=bench/RESULTS.md] [--work=DIR] [--train-frames=N] [Google Benchmark flags]
//
// Set-up (not timed; recordings are simulated through stages/sim into --work and reused from there):
//   training: 21 people, the franck.mp4 video person and ORL subjects 1-20 (view 1 each, a still "dummy
//     head"), each a training recording (thesis 5.2.1's trajectory, --train-frames frames, default 128)
//     in front of Middlebury cones or teddy; each collected as `headtrack train` does (level 0, the
//     40x48 window of the README's user centred on the truth's first face).
//   the SOM detector network (64 vectors): net::train_som on the first person, net::continue_som on
//     each next one ("not initializing the Detecting NN between training sessions");
//   the LAMSTAR detector (chapter 6; the thesis used it for one user): the same people's windows and
//     the two training backgrounds as non-face, for comparison;
//   tests, on backgrounds never used in training or tuning (Middlebury aloe and adirondack):
//     many faces: 6 recordings, the video person and 8 ORL people sweeping across the view at 1.1-1.8 m
//       (4 "seen": subjects 1-20 in another view than their training one; 4 "unseen": subjects 21-40);
//     one face: 6 recordings of one person alone (the video person, a seen and an unseen subject);
//     40 frames each, every 2nd evaluated (20 per recording) in the left image.
// Counting (documented in the results text): a ground-truth face is a person whose face centre is in
// the image and labelled that person in the label map, with at least half of its face box in view and
// labelled it, and a face at least 24 px wide; a detection (best first) is a true positive when its
// centre lies in such a face's box and the label map there is that person; a second detection on a
// face already found is a false positive; a detection on a face that is not a ground-truth face
// (mostly out of view, too small) is ignored; any other detection is a false positive; a
// ground-truth face without a true positive is a false negative.
// Timed (Google Benchmark, medians of the repetitions, default 3): each detector over one whole
// many-face 320x240 frame.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "eval/truth.hpp"
#include "io/frame_source.hpp"
#include "lamstar/model.hpp"
#include "lamstar/scan.hpp"
#include "net/training.hpp"
#include "peers/face_detector.hpp"
#include "peers/labelled_photos.hpp"
#include "profiling/machine.hpp"
#include "pyramid/pyramid.hpp"
#include "results_section.hpp"
#include "scan/detector_scan.hpp"
#include "sim_material.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

const cv::Size kFace{40, 48};  // the README user's window
constexpr int kLevels = 4;     // the faces of the test scenes are 40-66 px wide: up to 1.2^3
constexpr int kTestFrames = 40, kEvery = 2;
constexpr double kMinFace = 24;
constexpr int kManyRecordings = 6;
constexpr double kSomThresholds[] = {6, 8, 10, 12};  // percent; 10: the tracker's detection threshold
constexpr double kSomDefault = 10;

fs::path g_work;
bool g_remove_work = false;
int g_train_frames = 128;
std::string g_skip;

// --- material ------------------------------------------------------------------------------------------

struct Box {
  cv::Rect2d box;
  double score = 0;
};

// One detector behind one call: the boxes of a whole frame (level-0 pixels), best first.
struct Detector {
  std::string name;
  std::function<std::vector<Box>(const cv::Mat&)> detect;
};

struct TestFrame {
  int recording = 0;
  int64_t frame = 0;
  cv::Mat image;
  cv::Mat labels;
  std::vector<eval::TruthRow> people;
};

struct Material {
  net::SomBank som{kFace.width, kFace.height};
  std::unique_ptr<lamstar::Model> lamstar;
  lamstar::TrainingReport lamstar_report;
  double som_seconds = 0, lamstar_seconds = 0;
  size_t training_windows = 0;
  std::vector<int> seen_subjects;  // ORL subjects (1-based) trained
  std::vector<TestFrame> many, one;
  std::map<int, std::string> recording_names;
  std::map<std::pair<int, int>, std::string> person_names;  // (recording, person) -> name
  std::set<std::pair<int, int>> seen_people;                // (recording, person) trained
};
std::unique_ptr<Material> g_material;

sim::Scene base_scene(const fs::path& data, const std::string& background, int frames, uint64_t seed) {
  sim::Scene s;
  s.frames = frames;
  s.seed = seed;
  s.background = sim::middlebury_background(background, data);
  s.sensor.noise_sigma = 1.5;
  return s;
}

sim::PersonConfig training_person(const fs::path& data, int i) {
  sim::PersonConfig p = i == 0 ? sim::video_person(data, 0) : sim::orl_person(i, 1, data);
  p.name = i == 0 ? "video" : fmt::format("orl{}", i);
  p.trajectory.kind = sim::TrajectoryConfig::Kind::Training;
  return p;
}

// Reads every kEvery-th frame of a recording with its truth and left label map.
void read_test_frames(const fs::path& rec, int index, std::vector<TestFrame>& out) {
  const eval::Truth truth = eval::read_truth_csv(rec / "truth.csv");
  auto source = io::open_source(rec.string());
  cv::Mat l, r;
  io::FrameInfo info;
  for (int64_t f = 0; source->read(l, r, info); ++f) {
    if (f % kEvery != 0) continue;
    TestFrame t;
    t.recording = index;
    t.frame = info.frame_id;
    t.image = l.clone();
    t.labels = cv::imread((rec / "labels" / "left" / fmt::format("{:06d}.png", info.frame_id)).string(),
                          cv::IMREAD_UNCHANGED);
    if (t.labels.empty())
      throw io::InputError(rec.string() + ": no label map for frame " + std::to_string(f));
    const auto it = truth.frames.find(info.frame_id);
    if (it != truth.frames.end()) t.people = it->second;
    out.push_back(std::move(t));
  }
}

Material* material() {
  if (g_material) return g_material.get();
  if (!g_skip.empty()) return nullptr;
  const fs::path data = bench::data_folder(HEADTRACK_DATA_DEFAULT);
  if (!bench::has_shared_data(data)) {
    g_skip = fmt::format("the shared data folder ({}) is missing or incomplete: set HEADTRACK_DATA",
                         data.string());
    return nullptr;
  }
  auto m = std::make_unique<Material>();
  fs::create_directories(g_work);
  const char* who = "bench_detectors";
  // Training: 21 people, one after the other.
  lamstar::LamstarParams lp;
  lamstar::Trainer lamstar_trainer(kFace, lp);
  const std::vector<std::string> train_backgrounds = {"cones", "teddy"};
  double som_s = 0, lam_s = 0;
  for (int i = 0; i <= 20; ++i) {
    sim::Scene s = base_scene(data, train_backgrounds[static_cast<size_t>(i) % 2], g_train_frames,
                              100 + static_cast<uint64_t>(i));
    s.people.push_back(training_person(data, i));
    sim::validate(s, who);
    const fs::path rec = bench::ensure_recording(
        g_work / fmt::format("train{:02d}-{}-{}", i, s.people[0].name, g_train_frames), s, who);
    auto source = io::open_source(rec.string());
    track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
    if (rig.left->rectifies())
      throw std::runtime_error(rec.string() + ": expected the simulator's ideal rig");
    track::TrainOptions o;
    o.user = "people";
    o.frames = g_train_frames;
    o.left = bench::first_face(rec, kFace);
    o.on_frame = [&](const cv::Mat& l, const cv::Mat&, cv::Point cl, cv::Point) {
      const auto t0 = std::chrono::steady_clock::now();
      lamstar_trainer.add_face(l, cl);
      lam_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    const auto t0 = std::chrono::steady_clock::now();
    const track::CollectedTraining c = track::collect_training(*source, rig, o);
    const net::SomBank& set = c.left->training_set();
    m->som =
        i == 0 ? net::train_som(set, 64, net::SomParams{}, 1) : net::continue_som(m->som, set, {}, 1 + i);
    som_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m->training_windows += set.count();
    if (i > 0) m->seen_subjects.push_back(i);
  }
  for (const std::string& b : train_backgrounds) {
    sim::Scene s = base_scene(data, b, 4, 7);
    sim::validate(s, who);
    const fs::path rec = bench::ensure_recording(g_work / ("empty-" + b), s, who);
    auto source = io::open_source(rec.string());
    cv::Mat l, r;
    io::FrameInfo info;
    source->read(l, r, info);
    const auto t0 = std::chrono::steady_clock::now();
    lamstar_trainer.add_background(l, kLevels);
    lam_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const auto t0 = std::chrono::steady_clock::now();
  m->lamstar = std::make_unique<lamstar::Model>(lamstar_trainer.train(&m->lamstar_report));
  lam_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m->som_seconds = som_s;
  m->lamstar_seconds = lam_s;

  // Tests on the held-out backgrounds.
  const std::vector<std::string> test_backgrounds = {"aloe", "adirondack"};
  int index = 0;
  for (int k = 0; k < kManyRecordings; ++k, ++index) {
    sim::Scene s = base_scene(data, test_backgrounds[static_cast<size_t>(k) % 2], kTestFrames,
                              500 + static_cast<uint64_t>(k));
    sim::PersonConfig v = sim::video_person(data, 300 + 500 * k);
    v.name = "video";
    v.trajectory.kind = sim::TrajectoryConfig::Kind::Sweep;
    v.trajectory.from = {-150, 0, 1500};
    v.trajectory.to = {450, 0, 1500};
    s.people.push_back(std::move(v));
    std::vector<sim::PersonConfig> faces;
    for (int j = 0; j < 4; ++j) {
      const int seen = 1 + (5 * k + 3 * j) % 20, unseen = 21 + (5 * k + 3 * j) % 20;
      sim::PersonConfig a = sim::orl_person(seen, 1 + (2 + j) % 9 + 1, data);
      a.name = fmt::format("orl{}", seen);
      sim::PersonConfig b = sim::orl_person(unseen, 1, data);
      b.name = fmt::format("orl{}", unseen);
      faces.push_back(std::move(a));
      faces.push_back(std::move(b));
    }
    for (auto& p :
         sim::other_people_from_faces(8, 900 + static_cast<uint64_t>(k), s.rig, std::move(faces), 1800))
      s.people.push_back(std::move(p));
    sim::validate(s, who);
    const fs::path rec = bench::ensure_recording(g_work / fmt::format("many{}", k), s, who);
    for (size_t p = 0; p < s.people.size(); ++p) {
      const std::string& n = s.people[p].name;
      m->person_names[{index, static_cast<int>(p) + 1}] = n;
      const bool seen = n == "video" || (n.rfind("orl", 0) == 0 && std::stoi(n.substr(3)) <= 20);
      if (seen) m->seen_people.insert({index, static_cast<int>(p) + 1});
    }
    m->recording_names[index] = rec.filename().string();
    read_test_frames(rec, index, m->many);
  }
  const std::vector<std::pair<std::string, int>> alone = {{"video", 0}, {"orl", 4}, {"orl", 27}};
  for (int k = 0; k < 6; ++k, ++index) {
    const auto& [kind, subject] = alone[static_cast<size_t>(k) % 3];
    sim::Scene s = base_scene(data, test_backgrounds[static_cast<size_t>(k) / 3], kTestFrames,
                              700 + static_cast<uint64_t>(k));
    sim::PersonConfig p =
        kind == "video" ? sim::video_person(data, 900 + 200 * k) : sim::orl_person(subject, 6, data);
    p.name = kind == "video" ? "video" : fmt::format("orl{}", subject);
    p.trajectory.kind = sim::TrajectoryConfig::Kind::Sweep;
    p.trajectory.from = {-100, -40, 1250 + 60.0 * k};
    p.trajectory.to = {400, 40, 1250 + 60.0 * k};
    s.people.push_back(std::move(p));
    sim::validate(s, who);
    const fs::path rec = bench::ensure_recording(g_work / fmt::format("one{}", k), s, who);
    m->person_names[{index, 1}] = s.people[0].name;
    if (kind == "video" || subject <= 20) m->seen_people.insert({index, 1});
    m->recording_names[index] = rec.filename().string();
    read_test_frames(rec, index, m->one);
  }
  g_material = std::move(m);
  return g_material.get();
}

// --- the detectors -----------------------------------------------------------------------------------

// The networks over the pyramid of the frame (1/1.2 reductions), merged: every window mapped to level 0,
// those whose centre lies within half a face of a better one's dropped.
std::vector<Box> merge_levels(std::vector<Box> boxes) {
  std::stable_sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.score > b.score; });
  std::vector<Box> kept;
  for (const Box& b : boxes) {
    const cv::Point2d c(b.box.x + b.box.width / 2, b.box.y + b.box.height / 2);
    const bool near = std::any_of(kept.begin(), kept.end(), [&](const Box& k) {
      const cv::Point2d kc(k.box.x + k.box.width / 2, k.box.y + k.box.height / 2);
      return std::abs(kc.x - c.x) * 2 < std::max(k.box.width, b.box.width) &&
             std::abs(kc.y - c.y) * 2 < std::max(k.box.height, b.box.height);
    });
    if (!near) kept.push_back(b);
  }
  return kept;
}

cv::Rect2d window_box(const pyramid::Pyramid& pyr, int level, cv::Point centre) {
  const cv::Point2d c = pyr.to_base(cv::Point2d(centre), level);
  const cv::Point2d s = pyr.scale(level);
  const double w = kFace.width * s.x, h = kFace.height * s.y;
  return {c.x - w / 2, c.y - h / 2, w, h};
}

struct Pyramids {
  pyramid::Pyramid pyr{pyramid::PyramidConfig{{320, 240}, 1.2, kLevels - 1}};
  std::vector<cv::Mat> levels = std::vector<cv::Mat>(kLevels);
  void build(const cv::Mat& image) {
    levels[0] = image;
    std::vector<cv::Mat> reduced(kLevels - 1);
    pyr.process(image, reduced);
    for (int l = 1; l < kLevels; ++l) levels[static_cast<size_t>(l)] = reduced[static_cast<size_t>(l - 1)];
  }
};

Detector som_detector(const Material& m, double threshold) {
  auto scan = std::make_shared<scan::AllMaximaScan>(kFace.width, kFace.height);
  auto pyr = std::make_shared<Pyramids>();
  return {fmt::format("SOM detector, 21 people, {:g} %", threshold),
          [&m, scan, pyr, threshold](const cv::Mat& img) {
            pyr->build(img);
            std::vector<Box> all;
            for (int l = 0; l < kLevels; ++l) {
              for (const auto& f : scan->scan(pyr->levels[static_cast<size_t>(l)], m.som, threshold))
                all.push_back({window_box(pyr->pyr, l, f.centre), 100 - f.confidence});
            }
            return merge_levels(std::move(all));
          }};
}

Detector lamstar_detector(const Material& m) {
  auto scan = std::make_shared<lamstar::LevelScan>(*m.lamstar);
  auto pyr = std::make_shared<Pyramids>();
  return {"LAMSTAR, 21 people + 2 backgrounds", [scan, pyr](const cv::Mat& img) {
            pyr->build(img);
            std::vector<Box> all;
            for (int l = 0; l < kLevels; ++l) {
              for (const auto& h : scan->scan(pyr->levels[static_cast<size_t>(l)], {std::nullopt, -1}))
                all.push_back({window_box(pyr->pyr, l, h.centre), h.output.margin});
            }
            return merge_levels(std::move(all));
          }};
}

Detector peer(std::shared_ptr<peers::FaceDetector> d) {
  return {d->name(), [d](const cv::Mat& img) {
            std::vector<Box> out;
            for (const auto& x : d->detect(img)) out.push_back({x.box, x.score});
            return out;
          }};
}

std::vector<Detector> detectors(const Material& m, std::vector<std::string>* missing) {
  std::vector<Detector> ds;
  for (double t : kSomThresholds) ds.push_back(som_detector(m, t));
  ds.push_back(lamstar_detector(m));
  const fs::path data = bench::data_folder(HEADTRACK_DATA_DEFAULT);
  const auto try_peer = [&](const std::function<std::unique_ptr<peers::FaceDetector>()>& make) {
    try {
      ds.push_back(peer(make()));
    } catch (const io::InputError& e) {
      if (missing != nullptr) missing->push_back(e.what());
    }
  };
  peers::CascadeOptions haar;
  haar.min_size = {24, 24};
  try_peer([&] {
    return peers::make_cascade(peers::PeerKind::kHaar, peers::default_model(peers::PeerKind::kHaar), haar);
  });
  try_peer([&] {
    return peers::make_cascade(peers::PeerKind::kLbp, peers::default_model(peers::PeerKind::kLbp));
  });
  peers::CascadeOptions x2;
  x2.upscale = 2;
  try_peer([&] {
    return peers::make_cascade(peers::PeerKind::kLbp, peers::default_model(peers::PeerKind::kLbp), x2);
  });
  try_peer([&] { return peers::make_yunet(peers::default_model(peers::PeerKind::kYuNet, data)); });
  return ds;
}

// --- counting ------------------------------------------------------------------------------------------

struct Counts {
  int tp = 0, fp = 0, fn = 0, faces = 0, frames = 0;
  int seen_faces = 0, seen_tp = 0;
  std::map<std::pair<int, int>, std::pair<int, int>> person;  // (recording, person) -> (tp, gt frames)
  int persons() const { return static_cast<int>(person.size()); }
  int persons_found() const {
    int n = 0;
    for (const auto& [k, v] : person) n += 2 * v.first >= v.second;
    return n;
  }
};

bool ground_truth(const eval::TruthRow& p) {
  return p.visible_left && p.fraction_left >= 0.5 && p.face_w >= kMinFace;
}

bool in_face(const eval::TruthRow& p, cv::Point2d c) {
  return std::abs(c.x - p.left.x) <= p.face_w / 2 && std::abs(c.y - p.left.y) <= p.face_h / 2;
}

void count(const Material& m, const TestFrame& f, const std::vector<Box>& found, Counts& c) {
  ++c.frames;
  std::set<int> matched;
  for (const Box& b : found) {
    const cv::Point2d centre(b.box.x + b.box.width / 2, b.box.y + b.box.height / 2);
    const cv::Point px(static_cast<int>(std::lround(centre.x)), static_cast<int>(std::lround(centre.y)));
    const int label =
        cv::Rect(0, 0, f.labels.cols, f.labels.rows).contains(px) ? f.labels.at<uint8_t>(px) : 0;
    const eval::TruthRow* hit = nullptr;
    for (const eval::TruthRow& p : f.people) {
      if (p.person == label && in_face(p, centre)) hit = &p;
    }
    if (hit == nullptr) {
      ++c.fp;
    } else if (!ground_truth(*hit)) {
      // a face mostly out of view or too small: neither found nor missed
    } else if (matched.count(hit->person) != 0) {
      ++c.fp;  // a second detection on one face
    } else {
      matched.insert(hit->person);
      ++c.tp;
    }
  }
  for (const eval::TruthRow& p : f.people) {
    if (!ground_truth(p)) continue;
    ++c.faces;
    const bool tp = matched.count(p.person) != 0;
    c.fn += !tp;
    auto& pv = c.person[{f.recording, p.person}];
    pv.first += tp;
    ++pv.second;
    if (m.seen_people.count({f.recording, p.person}) != 0) {
      ++c.seen_faces;
      c.seen_tp += tp;
    }
  }
}

// --- the thesis's colour cue -----------------------------------------------------------------------------

// What the colour the thesis's LAMSTAR system used (6.1) could add, measured on the colour photographs of
// the shared data (dlib's PASCAL VOC photos, hand-labelled faces, varied light): a skin-colour gate (Chai
// and Ngan's box in YCrCb: 133 <= Cr <= 173, 77 <= Cb <= 127) that lets a window through to the network
// only when at least 30 % of its pixels are skin. Face windows: the labelled boxes; non-face windows: a
// grid (a quarter of a face apart) of the photo's median face size whose windows overlap no face.
std::string colour_cue(const fs::path& data) {
  const fs::path dir = data / "faces" / "dlib_pascal";
  if (!fs::exists(dir / "testing.xml")) return "";
  std::vector<peers::LabelledPhoto> photos = peers::read_imglab(dir / "testing.xml");
  for (auto& p : peers::read_imglab(dir / "training.xml")) photos.push_back(std::move(p));
  int faces = 0, faces_pass = 0;
  int64_t windows = 0, windows_pass = 0;
  double skin_pixels = 0, pixels = 0;
  for (const peers::LabelledPhoto& p : photos) {
    const cv::Mat bgr = cv::imread(p.file.string(), cv::IMREAD_COLOR);
    if (bgr.empty() || p.faces.empty()) continue;
    cv::Mat ycrcb, skin, sum;
    cv::cvtColor(bgr, ycrcb, cv::COLOR_BGR2YCrCb);
    cv::inRange(ycrcb, cv::Scalar(0, 133, 77), cv::Scalar(255, 173, 127), skin);
    cv::integral(skin / 255, sum, CV_32S);
    skin_pixels += cv::countNonZero(skin);
    pixels += static_cast<double>(skin.total());
    const auto share = [&](const cv::Rect& r0) {
      const cv::Rect r = r0 & cv::Rect(0, 0, skin.cols, skin.rows);
      if (r.area() == 0) return 0.0;
      const int s = sum.at<int>(r.y + r.height, r.x + r.width) - sum.at<int>(r.y, r.x + r.width) -
                    sum.at<int>(r.y + r.height, r.x) + sum.at<int>(r.y, r.x);
      return static_cast<double>(s) / r.area();
    };
    std::vector<int> sizes;
    for (const cv::Rect& f : p.faces) {
      ++faces;
      faces_pass += share(f) >= 0.3;
      sizes.push_back(f.width);
    }
    std::sort(sizes.begin(), sizes.end());
    const int w = sizes[sizes.size() / 2];
    for (int y = 0; y + w <= skin.rows; y += std::max(1, w / 4)) {
      for (int x = 0; x + w <= skin.cols; x += std::max(1, w / 4)) {
        const cv::Rect r(x, y, w, w);
        if (std::any_of(p.faces.begin(), p.faces.end(),
                        [&](const cv::Rect& f) { return (f & r).area() > 0; }))
          continue;
        ++windows;
        windows_pass += share(r) >= 0.3;
      }
    }
  }
  if (faces == 0) return "";
  return fmt::format(
      "**The thesis's colour cue.** The cameras here are grayscale (the thesis moved to infrared-lit gray "
      "images "
      "for the same reason it gives, 6.1: skin colour changes with the illumination), so the LAMSTAR "
      "detector "
      "runs on gray windows. What colour would add, measured on the shared data's {} colour photographs "
      "(dlib's PASCAL VOC photos, {} hand-labelled faces, varied light; the simulator renders gray): a "
      "skin-colour gate in front of the network (YCrCb box of Chai and Ngan, a window passes with at least "
      "30 % "
      "skin pixels) lets {} of the {} faces through ({:.0f} %) and stops {:.0f} % of the {} face-sized "
      "windows "
      "that overlap no face ({:.0f} % of all pixels are skin-coloured): a whole-frame scan would evaluate "
      "about "
      "{:.0f} % of its windows, and background textures that are not skin-coloured could no longer be false "
      "positives; the faces it stops (in shadow, tinted light) would be lost.\n\n",
      photos.size(), faces, faces_pass, faces, 100.0 * faces_pass / faces,
      windows ? 100.0 * static_cast<double>(windows - windows_pass) / static_cast<double>(windows) : 0.0,
      windows, pixels > 0 ? 100.0 * skin_pixels / pixels : 0.0,
      windows ? 100.0 * static_cast<double>(windows_pass) / static_cast<double>(windows) : 0.0);
}

// --- timing and the report -----------------------------------------------------------------------------

struct FrameTime {
  double wall_ms = 0, cpu_ms = 0;
};
std::map<std::string, FrameTime> g_frame_ms;  // median per whole frame, by detector

class Reporter : public benchmark::ConsoleReporter {
 public:
  int repetitions = 3;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!median && !(r.run_type == Run::RT_Iteration && repetitions <= 1)) continue;
      std::string name = r.run_name.function_name.substr(std::string("detect/").size());
      g_frame_ms[name] = {r.GetAdjustedRealTime(), r.GetAdjustedCPUTime()};
    }
  }
};

std::string table(const Material& m, const std::vector<Detector>& ds, bool many, const std::string& haar) {
  std::string t =
      "| detector | frames | faces | true positives | false positives | false negatives | tracker error (FP "
      "+ FN) | "
      "FP per frame | people found | " +
      std::string(many ? "seen / unseen TP % | " : "") + "ms per frame (CPU) | x Haar CPU time |\n";
  t += many ? "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
            : "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  const std::vector<TestFrame>& frames = many ? m.many : m.one;
  for (const Detector& d : ds) {
    Counts c;
    for (const TestFrame& f : frames) count(m, f, d.detect(f.image), c);
    const FrameTime ft = g_frame_ms.count(d.name) != 0 ? g_frame_ms.at(d.name) : FrameTime{};
    const double ms = ft.cpu_ms;
    const double haar_ms = g_frame_ms.count(haar) != 0 ? g_frame_ms.at(haar).cpu_ms : 0;
    std::string split;
    if (many) {
      const int unseen_faces = c.faces - c.seen_faces, unseen_tp = c.tp - c.seen_tp;
      split = fmt::format("{:.1f} / {:.1f} | ", c.seen_faces ? 100.0 * c.seen_tp / c.seen_faces : 0.0,
                          unseen_faces ? 100.0 * unseen_tp / unseen_faces : 0.0);
    }
    t += fmt::format(
        "| {} | {} | {} | {} ({:.1f} %) | {} | {} | {} | {:.2f} | {} of {} | {}{:.1f} ({:.1f}) | {} |\n",
        d.name, c.frames, c.faces, c.tp, c.faces ? 100.0 * c.tp / c.faces : 0.0, c.fp, c.fn, c.fp + c.fn,
        c.frames ? static_cast<double>(c.fp) / c.frames : 0.0, c.persons_found(), c.persons(), split,
        ft.wall_ms, ft.cpu_ms, haar_ms > 0 && ms > 0 ? fmt::format("{:.2f}", ms / haar_ms) : "-");
  }
  return t;
}

std::string report(const Material& m, const std::vector<Detector>& ds,
                   const std::vector<std::string>& missing, int repetitions, const std::string& load_before) {
  std::string haar;
  for (const Detector& d : ds)
    if (d.name.rfind("haar", 0) == 0) haar = d.name;
  std::string t = "## Detector-only mode (thesis 5.3.3; bench/bench_detectors)\n\n";
  t += fmt::format("Machine: {}. Load average (1, 5, 15 min) before the run: {}; after: {}.\n\n",
                   profiling::describe_machine(), load_before, bench::load_average());
  t += fmt::format(
      "The detector network (64 vectors of the 40x48 window) trained on 21 people one after the other "
      "without "
      "re-initializing (net::continue_som; the video person and ORL subjects 1-20, {} training frames each, "
      "{} windows in all, {:.1f} s of collection and SOM training), scanning whole frames on {} pyramid "
      "levels "
      "(1/1.2) and marking every local maximum under the threshold (scan::AllMaximaScan); the LAMSTAR "
      "detector "
      "trained on the same windows and the two training backgrounds ({:.1f} s, threshold {:.3f}); OpenCV's "
      "Haar "
      "cascade (scale 1.1, 3 neighbours, at least 24 px), the LBP cascade (its own 45 px minimum, and on the "
      "image enlarged twice), YuNet (score 0.6, NMS 0.3). Test frames: backgrounds never used in training or "
      "tuning (Middlebury aloe, adirondack); left image; one frame in {} of each 40. Counting: see the "
      "program's "
      "header comment (a second detection on one face is a false positive; faces mostly out of view or under "
      "{:g} px wide count neither way). \"people found\": a person counts as found when detected in at least "
      "half "
      "of the evaluated frames where it is a ground-truth face (the thesis counted 150 faces, not frames). "
      "Time: one whole many-face frame per detector, one thread (cv::setNumThreads(1)), median of {} "
      "repetitions, wall clock and (in brackets) the thread's CPU time, which the shared machine's load "
      "inflates least; the ratio is of CPU times.\n\n",
      g_train_frames, m.training_windows, m.som_seconds, kLevels, m.lamstar_seconds,
      m.lamstar->params().threshold, kEvery, kMinFace, repetitions);
  for (const std::string& e : missing) t += "Not run: " + e + "\n\n";
  t += "**Many faces** (6 recordings: the video person and 8 ORL people, 4 of them trained (\"seen\", in "
       "another "
       "view) and 4 not):\n\n";
  t += table(m, ds, true, haar);
  t += "\n**One face** (6 recordings of one person alone: the video person, a trained and an untrained ORL "
       "subject):\n\n";
  t += table(m, ds, false, haar);
  t += "\nThe thesis (Tables 5.1 and 5.2; 150 faces in an 8.5-minute video, and the thirty one-face training "
       "videos; the unit is a face, not a frame):\n\n";
  t += "| thesis | true positives | false positives | false negatives | tracker error "
       "|\n|---|---:|---:|---:|---:|\n";
  t += "| 150 faces, first test | 147 (98 %) | 52 | 3 | 55 |\n| 150 faces, second test | 144 (96 %) | 68 | 6 "
       "| 74 |\n";
  t += "| 150 faces, third test | 146 (97.3 %) | 57 | 4 | 61 |\n| 1 face, first test | 1 (100 %) | 5 | 0 | 5 "
       "|\n";
  t += "| 1 face, second test | 1 (100 %) | 4 | 0 | 4 |\n| 1 face, third test | 1 (100 %) | 3 | 0 | 3 |\n\n";
  t += colour_cue(bench::data_folder(HEADTRACK_DATA_DEFAULT));
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  std::vector<char*> args;
  int repetitions = 3;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else if (a.rfind("--train-frames=", 0) == 0) {
      g_train_frames = std::max(16, std::stoi(a.substr(15)));
    } else {
      if (a.rfind("--benchmark_repetitions=", 0) == 0) repetitions = std::max(1, std::stoi(a.substr(24)));
      args.push_back(argv[i]);
    }
  }
  if (g_work.empty()) {
    g_work = fs::temp_directory_path() /
             fmt::format("headtrack-bench-detectors-{}", static_cast<long long>(::getpid()));
    g_remove_work = true;
  }
  const std::string load_before = bench::load_average();
  cv::setNumThreads(1);  // every detector on one thread, as the project's own
  int rc = 0;
  try {
    Material* m = material();
    std::vector<Detector> ds;
    std::vector<std::string> missing;
    if (m != nullptr) ds = detectors(*m, &missing);
    for (const Detector& d : ds) {
      benchmark::RegisterBenchmark(
          ("detect/" + d.name).c_str(),
          [&d, m](benchmark::State& st) {
            const cv::Mat& img = m->many.front().image;
            for (auto _ : st) {
              const auto t0 = std::chrono::steady_clock::now();
              benchmark::DoNotOptimize(d.detect(img));
              st.SetIterationTime(
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
          })
          ->Iterations(1)
          ->Repetitions(repetitions)
          ->ReportAggregatesOnly(repetitions > 1)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
    int n = static_cast<int>(args.size());
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
    Reporter rep;
    rep.repetitions = repetitions;
    benchmark::RunSpecifiedBenchmarks(&rep);
    if (m == nullptr) {
      fmt::print(stderr, "bench_detectors: skipped: {}\n", g_skip);
    } else {
      const std::string t = report(*m, ds, missing, repetitions, load_before);
      fmt::print("\n{}", t);
      if (!results.empty()) {
        bench::write_results_section(results, "bench-detectors", t);
        fmt::print("wrote {}\n", results);
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_detectors: {}\n", e.what());
    rc = 1;
  }
  g_material.reset();
  if (g_remove_work) {
    std::error_code ignored;
    fs::remove_all(g_work, ignored);
  }
  benchmark::Shutdown();
  return rc;
}
