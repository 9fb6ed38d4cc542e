// Google Benchmark program for the whole pipeline (issue 5): replay throughput and processing latency
// (per frame, arrival to output, from the latency records) at 320x240 and 640x480, in tracking and in
// recognition mode, the flow graph against the serial runner in the same run, and ratios against the
// thesis (100 fps tracking, 9.2 fps recognition, 9 ms processing, at 320x240).
//
//   bench_pipeline [--results=bench/RESULTS.md] [--work=DIR] [Google Benchmark flags]
//
// The recordings are simulated and the user trained once at start-up (stages/sim and the training
// driver, as `headtrack simulate` and `train` do: the real face of ../shared/data when present, else a
// synthetic blob face), then preloaded into memory
// (MemorySource) so no file decoding is measured. Recognition mode is the tracker with a recognition
// threshold of 0 %: no window ever passes, so every frame runs both recognizers over every level (the
// thesis's recognition cost). --results writes the table of medians into the file between
// <!-- bench-pipeline:begin --> and <!-- bench-pipeline:end --> (the rest of the file is kept).
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "engine/flow/memory_source.hpp"
#include "engine/flow/session.hpp"
#include "engine/view/live_view.hpp"
#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "scan/background_test.hpp"
#include "scan/recognition_scan.hpp"
#include "sim/blob_face.hpp"
#include "sim/scene.hpp"
#include "sim/scene_flags.hpp"
#include "sim/simulation.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

// Simulates a recording into `dir` (written beside it, then renamed) unless it is there already.
void simulate_once(const fs::path& dir, const sim::SceneFlags& flags, const fs::path& data) {
  if (fs::exists(dir)) return;
  sim::SimulationOptions so;
  so.out = dir.string() + ".part";
  so.overwrite = true;
  sim::write_simulation(sim::build_scene(flags, data), so);
  fs::rename(so.out, dir);
}

// One image size's material: the test recording in memory, the rig and the trained profile.
struct Material {
  std::unique_ptr<engine::flow::MemorySource> frames;    // sweep-x: the target leaves the view at both ends
  std::unique_ptr<engine::flow::MemorySource> tracking;  // the target stays in view (in_view_csv)
  std::unique_ptr<track::Rig> rig;
  track::Profile profile;
  std::string target;
};

// The tracking recording's trajectory: a closed loop around the sweet spot (baseline/2, 0, 1540 mm),
// +-120 mm in x, +-40 mm in y, +-80 mm in depth, well inside both cameras' views (the face never leaves
// them), at most about 4 mm a frame at 30 fps.
void write_in_view_csv(const fs::path& file, int frames) {
  std::ofstream out(file);
  out << "frame,x_mm,y_mm,z_mm\n";
  const double pi = 3.14159265358979323846;
  for (int f = 0; f < frames; ++f) {
    const double t = 2 * pi * f / frames;
    out << fmt::format("{},{:.2f},{:.2f},{:.2f}\n", f, 150 + 120 * std::sin(t), 40 * std::sin(2 * t),
                       1540 + 80 * std::sin(t + 1.0));
  }
  if (!out.flush()) throw std::runtime_error(file.string() + ": cannot write");
}

fs::path g_work;
std::map<int, Material> g_material;  // by width

Material& material(int width) {
  auto it = g_material.find(width);
  if (it != g_material.end()) return it->second;
  const int height = width * 3 / 4;
  const fs::path dir = g_work / std::to_string(width);
  fs::create_directories(dir);
  const char* data_env = std::getenv("HEADTRACK_DATA");
  fs::path data = data_env != nullptr ? fs::path(data_env) : fs::path(HEADTRACK_DATA_DEFAULT);
  Material m;
  sim::SceneFlags scene;
  scene.size = fmt::format("{}x{}", width, height);
  scene.noise = 1;
  std::string train_target, test_target;
  if (fs::exists(data / "SOURCES.md")) {
    train_target = "video";
    test_target = "video:600";
    m.target = "the franck.mp4 face (shared data)";
  } else {
    data.clear();
    train_target = test_target = "image:" + sim::write_blob_face(dir).string() + "@0,0,100,120";
    m.target = "a synthetic blob face (no shared data)";
  }
  sim::SceneFlags train = scene, test = scene, stay = scene;
  train.target = train_target;
  train.trajectory = "training";
  train.frames = 512;
  train.seed = 1;
  test.target = test_target;
  test.trajectory = "sweep-x";
  test.frames = 200;
  test.seed = 2;
  stay.target = test_target;
  stay.trajectory = "csv:" + (dir / "in_view.csv").string();
  stay.frames = 200;
  stay.seed = 3;
  write_in_view_csv(dir / "in_view.csv", 200);
  simulate_once(dir / "train", train, data);
  simulate_once(dir / "test", test, data);
  simulate_once(dir / "in_view", stay, data);
  if (!fs::exists(dir / "profiles" / "bench")) {
    auto source = io::open_source((dir / "train").string());
    track::Rig rig = track::open_rig((dir / "train").string(), source->size(), std::nullopt, std::nullopt);
    track::TrainOptions to;
    to.user = "bench";
    to.frames = 512;
    to.left = track::parse_ellipse(sim::first_target_ellipse(dir / "train"));
    track::save_profile(dir / "profiles", track::train_user(*source, rig, to));
  }
  auto file = io::open_source((dir / "test").string());
  m.frames = std::make_unique<engine::flow::MemorySource>(*file);
  auto in_view = io::open_source((dir / "in_view").string());
  m.tracking = std::make_unique<engine::flow::MemorySource>(*in_view);
  // Both recordings come from one simulated rig (same size, baseline, field of view): one calibration.
  if (in_view->size() != file->size()) throw std::runtime_error("bench_pipeline: recordings of two sizes");
  m.rig = std::make_unique<track::Rig>(
      track::open_rig((dir / "test").string(), file->size(), std::nullopt, std::nullopt));
  m.profile = track::load_profile(dir / "profiles", "bench", m.rig->id);
  return g_material.emplace(width, std::move(m)).first->second;
}

// Several users at once (issue 17 item 2, track --max-users): two users trained from ORL faces of the
// shared data (subjects 11 and 12, view 1, 256 training frames, 320x240, Middlebury tsukuba behind) and
// a recording of both in view at once (later views, slow loops left and right of the sweet spot, never
// crossing) with an untrained third person (ORL 14) standing between them, higher up. Null without the
// shared data.
struct UsersMaterial {
  std::unique_ptr<engine::flow::MemorySource> frames;
  std::unique_ptr<track::Rig> rig;
  std::vector<track::Profile> profiles;
};
std::optional<UsersMaterial> g_users;

UsersMaterial* users_material() {
  if (g_users) return &*g_users;
  const char* data_env = std::getenv("HEADTRACK_DATA");
  const fs::path data = data_env != nullptr ? fs::path(data_env) : fs::path(HEADTRACK_DATA_DEFAULT);
  if (!fs::exists(data / "SOURCES.md")) return nullptr;
  const fs::path dir = g_work / "users320";
  fs::create_directories(dir);
  UsersMaterial m;
  for (int s : {11, 12}) {
    const std::string user = fmt::format("s{}", s);
    sim::SceneFlags train;
    train.size = "320x240";
    train.noise = 1;
    train.background = "middlebury:tsukuba";
    train.target = fmt::format("orl:{}/1", s);
    train.trajectory = "training";
    train.frames = 256;
    train.seed = static_cast<uint64_t>(s);
    const fs::path rec = dir / ("train_" + user);
    simulate_once(rec, train, data);
    if (!fs::exists(dir / "profiles" / user)) {
      auto source = io::open_source(rec.string());
      track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
      track::TrainOptions to;
      to.user = user;
      to.frames = 256;
      to.left = track::parse_ellipse(sim::first_target_ellipse(rec));
      track::save_profile(dir / "profiles", track::train_user(*source, rig, to));
    }
  }
  const fs::path scene = dir / "both.yml", both = dir / "both";
  if (!fs::exists(both)) {
    std::ofstream(scene) << R"(frames: 200
seed: 4
background: {type: middlebury, name: tsukuba}
people:
  - {name: s11, type: orl, subject: 11, view: 9,
     trajectory: {type: sweep, from: [-20, 40, 1400], to: [60, 20, 1500], period_s: 5}}
  - {name: s12, type: orl, subject: 12, view: 8,
     trajectory: {type: sweep, from: [320, 30, 1550], to: [260, 50, 1450], period_s: 4}}
  - {name: stranger, type: orl, subject: 14, view: 9, trajectory: {type: static, at: [150, -220, 1600]}}
sensor: {noise_sigma: 1}
)";
    sim::SimulationOptions so;
    so.out = both.string() + ".part";
    so.overwrite = true;
    sim::write_simulation(sim::load_scene(scene, data), so);
    fs::rename(so.out, both);
  }
  auto file = io::open_source(both.string());
  m.frames = std::make_unique<engine::flow::MemorySource>(*file);
  m.rig =
      std::make_unique<track::Rig>(track::open_rig(both.string(), file->size(), std::nullopt, std::nullopt));
  for (const char* user : {"s11", "s12"})
    m.profiles.push_back(track::load_profile(dir / "profiles", user, m.rig->id));
  g_users.emplace(std::move(m));
  return &*g_users;
}

// --scan-profile: where a recognition frame's time goes. For the first `frames` frames of the
// recording, both sides' pyramids (the rig's front ends) and, per side and level, the recognition
// scan as the tracker runs it (its default parameters, threshold 0 %: never found, so every level is
// scanned as in recognition mode), bounded and unbounded, and the background test's cost (one
// window gather pair and SAD per accepted window: timed on the level's best position). Prints
// evaluations per part (coarse grid, climbs, refinement) and the median CPU time per scan.
// This thread's CPU time: on a shared machine, less disturbed by the other programs than wall time.
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) / 1e3;
}

void scan_profile(int width, int frames, int repetitions) {
  Material& m = material(width);
  engine::flow::MemorySource& src = *m.frames;
  src.rewind();
  struct Side {
    const char* name;
    track::CameraFrontEnd* fe;
    const net::SomBank* bank;
    std::vector<track::ImagePyramid> pyramids;
  };
  std::vector<Side> sides = {{"left", m.rig->left.get(), &m.profile.left.recognizer, {}},
                             {"right", m.rig->right.get(), &m.profile.right.recognizer, {}}};
  cv::Mat l, r;
  io::FrameInfo info;
  for (int f = 0; f < frames && src.read(l, r, info); ++f) {
    for (Side& s : sides) {
      track::ImagePyramid p;
      s.fe->process(s.name[0] == 'l' ? l : r, p);
      for (cv::Mat& lv : p.level) lv = lv.clone();  // own the pixels (level 0 may be a header)
      s.pyramids.push_back(std::move(p));
    }
  }
  src.rewind();
  const cv::Size face = m.profile.face;
  fmt::print(
      "scan profile {}x{}, face {}x{}, recognizer bank {} vectors of {} bytes, {} frames, "
      "median of {} passes\n",
      width, width * 3 / 4, face.width, face.height, m.profile.left.recognizer.count(),
      m.profile.left.recognizer.length(), sides[0].pyramids.size(), repetitions);
  fmt::print(
      "| side | level | image | coarse | climbs | refine | evaluations | unbounded | exhaustive | CPU "
      "us/scan bounded | "
      "us/scan unbounded | us/evaluation (unbounded) "
      "|\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  double total_bounded = 0, total_unbounded = 0;
  for (Side& s : sides) {
    for (int lv = 0; lv < track::kLevels; ++lv) {
      const cv::Size size = s.pyramids[0].level[static_cast<size_t>(lv)].size();
      scan::RecognitionScan scan(face.width, face.height, size);
      double t[2] = {0, 0};
      scan::ScanStats st;
      uint64_t evals[2] = {0, 0};
      for (int bounded = 0; bounded < 2; ++bounded) {
        scan::RecognitionParams params;
        params.threshold_percent = 0.0;
        params.bounded = bounded == 1;
        std::vector<double> times;
        for (int rep = 0; rep < repetitions; ++rep) {
          st = {};
          evals[bounded] = 0;
          const double t0 = thread_cpu_us();
          for (const track::ImagePyramid& p : s.pyramids) {
            const scan::ScanResult res = scan.scan(p.level[static_cast<size_t>(lv)], *s.bank, params);
            evals[bounded] += res.evaluations;
            st.coarse += scan.stats().coarse;
            st.climb += scan.stats().climb;
            st.refine += scan.stats().refine;
          }
          times.push_back((thread_cpu_us() - t0) / static_cast<double>(s.pyramids.size()));
        }
        std::sort(times.begin(), times.end());
        t[bounded] = times[times.size() / 2];
      }
      const double n = static_cast<double>(s.pyramids.size());
      const scan::WindowScorer scorer(face.width, face.height);
      const cv::Rect valid = scorer.centres(size);
      fmt::print(
          "| {} | {} | {}x{} | {:.0f} | {:.0f} | {:.0f} | {:.0f} | {:.0f} | {} | {:.0f} | {:.0f} | {:.2f} "
          "|\n",
          s.name, lv, size.width, size.height, static_cast<double>(st.coarse) / n,
          static_cast<double>(st.climb) / n, static_cast<double>(st.refine) / n,
          static_cast<double>(evals[1]) / n, static_cast<double>(evals[0]) / n, valid.area(), t[1], t[0],
          t[0] / (static_cast<double>(evals[0]) / n));
      total_bounded += t[1];
      total_unbounded += t[0];
    }
  }
  // The background test: one gather pair and one SAD at the accepted window of each level.
  scan::BackgroundTest bg(sides[0].pyramids[0].level[0], face.width, face.height);
  const cv::Point centre(width / 2, width * 3 / 8);
  const double t0 = thread_cpu_us();
  uint64_t sink = 0;
  for (int i = 0; i < 10000; ++i)
    sink += bg.background_sad(sides[0].pyramids[static_cast<size_t>(i) % sides[0].pyramids.size()].level[0],
                              centre);
  const double bg_us = (thread_cpu_us() - t0) / 1e4;
  fmt::print(
      "recognition scans of one frame (both sides, {} levels): {:.0f} us bounded, {:.0f} us unbounded "
      "({:.2f}x); background test {:.2f} us a window (checksum {})\n",
      track::kLevels, total_bounded, total_unbounded, total_unbounded / total_bounded, bg_us, sink % 10);
}

enum class Runner { serial, graph };
// tracking: the in-view recording, frames before the first lock (the warm-up) left out of every
// figure; mixed: the sweep-x recording, every frame (recognition before the lock and after each exit);
// recognition: the sweep-x recording with a 0 % recognition threshold (never found: every frame
// scans both sides over every level).
enum class Mode { tracking, mixed, recognition };

const char* to_string(Mode m) {
  return m == Mode::tracking ? "tracking" : m == Mode::mixed ? "mixed" : "recognition";
}

struct Case {
  int width;
  Mode mode;
  Runner runner;
  int tokens;
  int repeat;           // passes over the 200 frames per iteration, each with a fresh tracker
  double pace_fps = 0;  // > 0: frames delivered at this camera rate (PacedSource), graph in live mode
  bool view = false;    // with the live view's tap (track --view: 30 frames a second encoded for the page)
  // The full-frame front end on every frame (tracker config window_front_end: false), the baseline of
  // the window-only front end (issue 19), which every other case runs.
  bool full_frame = false;
  // > 0: the two-user material (UsersMaterial, tracking mode), this many tracked at once (--max-users).
  int users = 0;
  // The tracking recording played this many times in a row in one session (its trajectory is a closed
  // loop: the last frame leads into the first): passes as long as several display periods of the view.
  int loops = 1;
};

// A camera at `fps` over a recording in memory: frame k is due at start + k / fps (start: the first
// read). A read before the next frame is due sleeps until it is; a read that comes late gets the
// newest frame already due and skips the older ones (a camera keeps only its latest frame), counted.
// Only the engine's public FrameSource interface: the runners are the ones `headtrack track` uses.
class PacedSource : public io::FrameSource {
 public:
  PacedSource(engine::flow::MemorySource& in, double fps)
      : in_(in), period_ns_(static_cast<int64_t>(std::llround(1e9 / fps))), fps_(fps) {}
  cv::Size size() const override { return in_.size(); }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return -1; }  // a camera: no end known (the session runs it live)
  std::string describe() const override { return fmt::format("paced:{}@{}", in_.describe(), fps_); }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override {
    const int64_t now = engine::steady_now_ns();
    if (start_ns_ < 0) start_ns_ = now;
    const int64_t newest_due = (now - start_ns_) / period_ns_;
    for (; next_ < newest_due; ++next_, ++skipped_) {
      if (!in_.read(left, right, info)) return false;
    }
    const int64_t due = start_ns_ + next_ * period_ns_;
    if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
    ++next_;
    return in_.read(left, right, info);
  }
  int64_t skipped() const { return skipped_; }

 private:
  engine::flow::MemorySource& in_;
  int64_t period_ns_;
  double fps_;
  int64_t start_ns_ = -1;
  int64_t next_ = 0;
  int64_t skipped_ = 0;
};

// The index of the nearest-rank p-quantile of n > 0 values in order.
size_t nearest_rank(size_t n, double p) {
  return std::min(n - 1, static_cast<size_t>(std::ceil(p * static_cast<double>(n))) - 1);
}

// Nearest rank, in microseconds.
double percentile_us(const std::vector<int64_t>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  return static_cast<double>(sorted[nearest_rank(sorted.size(), p)]) / 1e3;
}

// One pass over the case's recording with a fresh session (tracker, graph, view when the case has one):
// the recording's last frame does not continue into its first.
struct Pass {
  std::vector<int64_t> latency;        // arrival -> output (ns) of each measured frame
  std::vector<int64_t> track_latency;  // the same, frames in TRACK (several users: every track locked)
  int64_t frames = 0;                  // frames counted for the throughput, over `seconds`
  double seconds = 0;
  int64_t warmup = 0, lost = 0, tracked = 0;
};

struct Sample {
  int64_t latency_ns, output_ns;
  bool track;
};

struct CaseInputs {
  Material* m = nullptr;
  UsersMaterial* um = nullptr;
  engine::flow::MemorySource* frames = nullptr;
  std::vector<const track::Profile*> users;
  track::TrackerConfig config;
};

// The material of a case; false (and the state skipped) when it needs shared data that is missing.
bool case_inputs(benchmark::State& state, const Case& c, CaseInputs& in) {
  if (c.users > 0) {
    in.um = users_material();
    if (in.um == nullptr) {
      state.SkipWithError("several users need the shared data's ORL faces (HEADTRACK_DATA)");
      return false;
    }
    for (const track::Profile& p : in.um->profiles) in.users.push_back(&p);
  }
  in.m = &material(c.width);
  if (c.mode == Mode::recognition) in.config.recognition_threshold = 0.0;
  in.config.window_front_end = !c.full_frame;
  in.frames = in.um != nullptr           ? in.um->frames.get()
              : c.mode == Mode::tracking ? in.m->tracking.get()
                                         : in.m->frames.get();
  if (c.loops > 1 && in.um == nullptr && c.mode == Mode::tracking) {
    static std::map<std::pair<int, int>, std::unique_ptr<engine::flow::MemorySource>> looped;
    auto& l = looped[{c.width, c.loops}];
    if (!l) {
      in.frames->rewind();
      l = std::make_unique<engine::flow::MemorySource>(*in.frames, -1, c.loops);
      in.frames->rewind();
    }
    in.frames = l.get();
  }
  return true;
}

Pass run_pass(const Case& c, CaseInputs& in, std::vector<Sample>& samples) {
  engine::flow::MemorySource& frames = *in.frames;
  frames.rewind();
  std::optional<PacedSource> paced;
  if (c.pace_fps > 0) paced.emplace(frames, c.pace_fps);
  io::FrameSource& src = paced ? static_cast<io::FrameSource&>(*paced) : frames;
  // A paced source is a camera (no frame count): the graph runs in live mode, a frame that finds no free
  // token is dropped at the head, and the reading thread sleeps in read() between frames.
  engine::flow::SessionDescription d;
  d.tracker = in.config;
  d.serial = c.runner == Runner::serial;
  d.graph.tokens = c.tokens;
  if (c.view) {
    engine::view::ViewOptions vo;
    vo.address.port = 0;  // a free port on 127.0.0.1
    d.tap = engine::view::live_view_tap(vo, nullptr);
  }
  d.max_users = std::max(1, c.users);
  std::optional<engine::flow::Session> session;
  if (in.um != nullptr)
    session.emplace(src, *in.um->rig, in.users, std::nullopt, d);
  else
    session.emplace(src, *in.m->rig, in.m->profile, std::nullopt, d);
  samples.clear();
  // In TRACK: every track (several users: all of them locked).
  const engine::flow::SessionResult r = session->run([&](const engine::flow::FrameWork& w) {
    bool track = w.pose.mode == headtrack::Mode::kTrack;
    for (const track::Pose& p : w.more_poses) track = track && p.mode == headtrack::Mode::kTrack;
    samples.push_back({w.record.output_ns - w.record.arrival_ns, w.record.output_ns, track});
  });
  Pass out;
  out.lost = r.run.dropped_total() + (paced ? paced->skipped() : 0);
  // Tracking: from the first frame in TRACK on (the warm-up before it is stated, not measured), and after
  // the frames that arrived while the warm-up's recognition frames were still in the graph (with more
  // than one token they queued behind them: part of the warm-up too).
  size_t first = 0;
  if (c.mode == Mode::tracking) {
    while (first < samples.size() && !samples[first].track) ++first;
    if (first > 0) {
      const int64_t warm_end = samples[first - 1].output_ns;
      while (first < samples.size() && samples[first].output_ns - samples[first].latency_ns < warm_end)
        ++first;
    }
  }
  out.warmup = static_cast<int64_t>(first);
  out.latency.reserve(samples.size() - first);
  for (size_t i = first; i < samples.size(); ++i) {
    out.latency.push_back(samples[i].latency_ns);
    if (samples[i].track) out.track_latency.push_back(samples[i].latency_ns);
    out.tracked += samples[i].track;
  }
  if (c.mode == Mode::tracking || c.pace_fps > 0) {
    // Throughput after the warm-up: frames out between the first tracked frame's output and the last
    // one's.
    if (samples.size() > first + 1) {
      out.frames = static_cast<int64_t>(samples.size() - first - 1);
      out.seconds = static_cast<double>(samples.back().output_ns - samples[first].output_ns) / 1e9;
    }
  } else {
    out.frames = r.run.frames;
    out.seconds = r.run.seconds;
  }
  return out;
}

void bm_pipeline(benchmark::State& state, Case c) {
  CaseInputs in;
  if (!case_inputs(state, c, in)) return;
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(in.frames->loaded()));
  int64_t tracked = 0, total = 0, frames_done = 0, warmup = 0, lost = 0, passes = 0;
  double seconds = 0;
  std::vector<int64_t> all_latency, track_latency;
  for (auto _ : state) {
    double s = 0;
    for (int pass = 0; pass < c.repeat; ++pass) {
      const Pass p = run_pass(c, in, samples);
      lost += p.lost;
      warmup += p.warmup;
      ++passes;
      all_latency.insert(all_latency.end(), p.latency.begin(), p.latency.end());
      track_latency.insert(track_latency.end(), p.track_latency.begin(), p.track_latency.end());
      tracked += p.tracked;
      total += static_cast<int64_t>(p.latency.size());
      frames_done += p.frames;
      seconds += p.seconds;
      s += p.seconds;
    }
    state.SetIterationTime(s);
  }
  std::sort(all_latency.begin(), all_latency.end());
  std::sort(track_latency.begin(), track_latency.end());
  state.counters["p99_track_us"] = percentile_us(track_latency, 0.99);
  state.counters["fps"] = seconds > 0 ? static_cast<double>(frames_done) / seconds : 0;
  state.counters["p50_us"] = percentile_us(all_latency, 0.50);
  state.counters["p99_us"] = percentile_us(all_latency, 0.99);
  state.counters["p999_us"] = percentile_us(all_latency, 0.999);
  state.counters["track_share"] = total > 0 ? static_cast<double>(tracked) / static_cast<double>(total) : 0;
  state.counters["warmup"] = passes > 0 ? static_cast<double>(warmup) / static_cast<double>(passes) : 0;
  state.counters["lost"] = passes > 0 ? static_cast<double>(lost) / static_cast<double>(passes) : 0;
  state.SetItemsProcessed(frames_done);
}

// The live view's cost, paired (issue 16): each iteration runs the case's passes twice over, once
// without the view's tap and once with it, alternating which goes first, so both see the same
// machine; then fps (frames / seconds) and p99 of each arm's frames pooled over every pass, their
// ratios, and a 95 % interval of each ratio by resampling the pairs of passes (bootstrap, fixed seed).
// A pooled p99 rests on every frame of the call (about 1 % of tens of thousands), not on the median of
// per-repetition p99s, which vary by 11-24 % from one repetition to the next on this machine. Each pass
// is one session over the recording played Case::loops times: the view's start-up (its server's threads)
// is paid once a session, as a user pays it, not once per 200 frames.
struct ArmStats {
  double fps = 0, p50 = 0, p99 = 0;
};

// p50 and p99 (us) of the parts' values pooled: one copy into scratch, two selections (the second over
// the values from the p50 on).
void pooled_p50_p99(const std::vector<const std::vector<int64_t>*>& parts, std::vector<int64_t>& scratch,
                    ArmStats& st) {
  scratch.clear();
  for (const auto* v : parts) scratch.insert(scratch.end(), v->begin(), v->end());
  if (scratch.empty()) return;
  const auto at = [&](size_t i) { return scratch.begin() + static_cast<std::ptrdiff_t>(i); };
  const size_t i50 = nearest_rank(scratch.size(), 0.50), i99 = nearest_rank(scratch.size(), 0.99);
  std::nth_element(scratch.begin(), at(i50), scratch.end());
  std::nth_element(at(i50), at(i99), scratch.end());
  st.p50 = static_cast<double>(scratch[i50]) / 1e3;
  st.p99 = static_cast<double>(scratch[i99]) / 1e3;
}

void bm_view_paired(benchmark::State& state, Case c) {
  CaseInputs in;
  if (!case_inputs(state, c, in)) return;
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(in.frames->loaded()));
  struct Arm {
    std::vector<std::vector<int64_t>> latency;  // per pass
    std::vector<int64_t> frames;
    std::vector<double> seconds;
  } arms[2];  // [0] without the view, [1] with it
  int64_t iteration = 0;
  for (auto _ : state) {
    double s = 0;
    for (int pass = 0; pass < c.repeat; ++pass) {
      const bool view_first = (iteration + pass) % 2 == 1;
      for (int k = 0; k < 2; ++k) {
        Case arm = c;
        arm.view = view_first == (k == 0);
        Pass p = run_pass(arm, in, samples);
        Arm& a = arms[arm.view ? 1 : 0];
        a.latency.push_back(std::move(p.latency));
        a.frames.push_back(p.frames);
        a.seconds.push_back(p.seconds);
        s += p.seconds;
      }
    }
    ++iteration;
    state.SetIterationTime(s);
  }
  const size_t pairs = std::min(arms[0].latency.size(), arms[1].latency.size());
  if (pairs == 0) return;
  std::vector<int64_t> scratch;
  const auto stats = [&](const Arm& a, const std::vector<size_t>& pick) {
    std::vector<const std::vector<int64_t>*> parts;
    int64_t frames = 0;
    double seconds = 0;
    for (size_t i : pick) {
      parts.push_back(&a.latency[i]);
      frames += a.frames[i];
      seconds += a.seconds[i];
    }
    ArmStats st;
    st.fps = seconds > 0 ? static_cast<double>(frames) / seconds : 0;
    pooled_p50_p99(parts, scratch, st);
    return st;
  };
  std::vector<size_t> all(pairs);
  for (size_t i = 0; i < pairs; ++i) all[i] = i;
  const ArmStats none = stats(arms[0], all), view = stats(arms[1], all);
  const auto ratio = [](double a, double b) { return a > 0 ? b / a : 0.0; };
  constexpr int kResamples = 400;
  std::vector<double> fps_ratios, p99_ratios;
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<size_t> draw(0, pairs - 1);
  std::vector<size_t> pick(pairs);
  for (int b = 0; b < kResamples; ++b) {
    for (size_t& i : pick) i = draw(rng);
    const ArmStats x = stats(arms[0], pick), y = stats(arms[1], pick);
    fps_ratios.push_back(ratio(x.fps, y.fps));
    p99_ratios.push_back(ratio(x.p99, y.p99));
  }
  const auto interval = [](std::vector<double>& v, double q) {
    const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
    return v[i];
  };
  state.counters["pairs"] = static_cast<double>(pairs);
  state.counters["fps"] = none.fps;
  state.counters["fps_view"] = view.fps;
  state.counters["fps_ratio"] = ratio(none.fps, view.fps);
  state.counters["fps_ratio_lo"] = interval(fps_ratios, 0.025);
  state.counters["fps_ratio_hi"] = interval(fps_ratios, 0.975);
  state.counters["p50_us"] = none.p50;
  state.counters["p50_view_us"] = view.p50;
  state.counters["p99_us"] = none.p99;
  state.counters["p99_view_us"] = view.p99;
  state.counters["p99_ratio"] = ratio(none.p99, view.p99);
  state.counters["p99_ratio_lo"] = interval(p99_ratios, 0.025);
  state.counters["p99_ratio_hi"] = interval(p99_ratios, 0.975);
}

// A frame for the view's benchmarks: two flat images of width x height, a located face in the middle.
engine::flow::FrameWork view_bench_frame(int width, int height) {
  engine::flow::FrameWork w;
  w.left.level[0] = cv::Mat(height, width, CV_8U, cv::Scalar(100));
  w.right.level[0] = cv::Mat(height, width, CV_8U, cv::Scalar(120));
  w.pose.located = w.pose.valid = true;
  w.pose.window = {40, 48};
  w.pose.centre = {static_cast<float>(width) / 2, static_cast<float>(height) / 2};
  return w;
}

// The live view's cost on the tracker's thread: one on_frame call, with a frame not due (the counters and
// rings only) or due every call (the images copied, at 640x480 reduced, into the triple buffer, the
// encoder woken); the frame's width is the second argument.
void bm_view_tap(benchmark::State& state) {
  engine::view::ViewOptions vo;
  vo.address.port = 0;
  vo.display_fps = state.range(0) != 0 ? 1e9 : 1e-6;
  const int width = static_cast<int>(state.range(1)), height = width * 3 / 4;
  engine::view::SceneInfo scene;
  scene.image = {width, height};
  engine::view::LiveView view(vo, scene);
  engine::flow::FrameWork w = view_bench_frame(width, height);
  int64_t id = 0;
  for (auto _ : state) {
    w.pose.frame_id = w.info.frame_id = id++;
    view.on_frame(w, false);
  }
  view.flush();
}

// The encoder thread's whole work for one frame taken, on the tracker's rings full (a second of 1000 fps
// frames, every stage stamped, every pose valid): the tracker's on_frame of a frame due, then the wait
// until the encoder published it (the reduction, the BMPs, the state JSON with its trail and latency
// percentiles). The frame's width is the argument.
void bm_view_publish(benchmark::State& state) {
  engine::view::ViewOptions vo;
  vo.address.port = 0;
  vo.display_fps = 1e9;  // every frame due
  const int width = static_cast<int>(state.range(0)), height = width * 3 / 4;
  engine::view::SceneInfo scene;
  scene.image = {width, height};
  engine::view::LiveView view(vo, scene);
  engine::flow::FrameWork w = view_bench_frame(width, height);
  int64_t id = 0;
  const auto frame = [&] {
    const int64_t t = engine::steady_now_ns();
    w.pose.frame_id = w.info.frame_id = id;
    w.info.left_timestamp_ns = id * 1'000'000;
    w.pose.smoothed_mm = {static_cast<float>(id % 200), 0.F, 1500.F};
    w.record.arrival_ns = t - 300'000;
    for (size_t i = 0; i < engine::kStageCount; ++i) {
      w.record.stamp_start(engine::stage_at(i), t - 300'000 + static_cast<int64_t>(i) * 20'000 + id % 7);
      w.record.stamp_end(engine::stage_at(i), t - 290'000 + static_cast<int64_t>(i) * 20'000 + id % 13);
    }
    w.record.output_ns = t;
    ++id;
    view.on_frame(w, false);
  };
  for (int k = 0; k < engine::view::LiveView::kHistory; ++k) frame();
  view.flush();
  for (auto _ : state) {
    frame();
    view.flush();
  }
}

// The encoding of one image for the page: BMP (what the encoder thread makes for every frame taken; the
// page loads it over loopback) or JPEG (the page's quality: made by a server thread for a page on another
// machine, and before issue 16's BMP by the encoder thread for every frame), on a frame of the tracking
// recording's material (first argument: its width), at its own size (second argument 1) or reduced as the
// view sends it (at most ViewOptions::max_image_width wide).
void bm_view_encode(benchmark::State& state, engine::view::ImageFormat format) {
  Material& m = material(static_cast<int>(state.range(0)));
  cv::Mat left, right;
  io::FrameInfo info;
  m.tracking->rewind();
  m.tracking->read(left, right, info);
  const engine::view::ViewOptions vo;
  cv::Mat shown = left;
  if (state.range(1) == 0) {
    int r = 1;
    while (left.cols / r > vo.max_image_width) r *= 2;
    if (r > 1) cv::resize(left, shown, cv::Size(left.cols / r, left.rows / r), 0, 0, cv::INTER_AREA);
  }
  state.SetLabel(fmt::format("{}x{}", shown.cols, shown.rows));
  for (auto _ : state) benchmark::DoNotOptimize(engine::view::encode_image(shown, format, vo.jpeg_quality));
}

// The tables' words for a case's input and runner.
std::string input_label(const Case& c) {
  return c.pace_fps > 0 ? fmt::format("paced {:.0f} fps", c.pace_fps) : "replay";
}
std::string runner_label(const Case& c) {
  return c.runner == Runner::serial ? "serial" : fmt::format("graph, {} tokens", c.tokens);
}

std::string runner_name(const Case& c) {
  return c.runner == Runner::serial ? "serial" : fmt::format("graph_tokens{}", c.tokens);
}

std::string case_name(const Case& c) {
  const std::string pace = c.pace_fps > 0 ? fmt::format("/paced{:.0f}", c.pace_fps) : "";
  return fmt::format("pipeline/{}x{}/{}{}/{}{}{}{}", c.width, c.width * 3 / 4, to_string(c.mode), pace,
                     runner_name(c), c.view ? "/view" : "", c.full_frame ? "/full_frame" : "",
                     c.users > 0 ? fmt::format("/users{}", c.users) : "");
}

std::vector<Case> cases() {
  std::vector<Case> cs;
  for (int width : {320, 640}) {
    for (Mode mode : {Mode::tracking, Mode::mixed, Mode::recognition}) {
      // Recognition is ~50x slower per frame: fewer passes.
      const int repeat = mode == Mode::recognition ? 1 : (width == 320 ? 5 : 2);
      cs.push_back({width, mode, Runner::serial, 0, repeat});
      for (int tokens : {1, 2, 4}) cs.push_back({width, mode, Runner::graph, tokens, repeat});
    }
  }
  // Tracking at a camera's rate (the latency of a frame that finds the pipeline idle, no queueing
  // behind the replay head): 1000 fps at 320x240, 500 fps at 640x480 (the goals' rates).
  for (int width : {320, 640}) {
    const double rate = width == 320 ? 1000 : 500;
    cs.push_back({width, Mode::tracking, Runner::serial, 0, 2, rate});
    for (int tokens : {1, 2, 4}) cs.push_back({width, Mode::tracking, Runner::graph, tokens, 2, rate});
  }
  // The same runs with the live view's tap (issue 16: within 3 % of the runs without it).
  for (int width : {320, 640}) {
    const int repeat = width == 320 ? 5 : 2;
    cs.push_back({width, Mode::tracking, Runner::serial, 0, repeat, 0, true});
    cs.push_back({width, Mode::tracking, Runner::graph, 2, repeat, 0, true});
    cs.push_back({width, Mode::tracking, Runner::graph, 2, 2, width == 320 ? 1000.0 : 500.0, true});
  }
  // Issue 19: the tracking runs with the full-frame front end, the baseline of the window-only one.
  for (int width : {320, 640}) {
    const int repeat = width == 320 ? 5 : 2;
    cs.push_back({width, Mode::tracking, Runner::serial, 0, repeat, 0, false, true});
    for (int tokens : {1, 2, 4})
      cs.push_back({width, Mode::tracking, Runner::graph, tokens, repeat, 0, false, true});
    const double rate = width == 320 ? 1000 : 500;
    cs.push_back({width, Mode::tracking, Runner::graph, 1, 2, rate, false, true});
  }
  // Issue 17 item 2: one and two users tracked at once on the same two-user recording, 320x240.
  for (int users : {1, 2}) {
    cs.push_back({320, Mode::tracking, Runner::serial, 0, 5, 0, false, false, users});
    for (int tokens : {1, 2})
      cs.push_back({320, Mode::tracking, Runner::graph, tokens, 5, 0, false, false, users});
  }
  return cs;
}

// The live view's paired cases (bm_view_paired): the view's runs of cases() again, each arm's passes
// interleaved with the other's; `iterations` pairs of `repeat` passes each.
struct PairedCase {
  Case c;
  int iterations;
};

std::string paired_name(const Case& c) {
  Case none = c;
  none.view = false;
  return case_name(none) + "/view_paired";
}

// Each pass one session over the recording played several times (Case::loops): 2000 frames at 320x240
// (about 0.2 s in replay, six of the view's 33 ms periods), 800 at 640x480; paced, 400 frames (0.4 s at
// 1000 fps, 0.8 s at 500 fps). 30 pairs of passes each.
std::vector<PairedCase> paired_cases() {
  std::vector<PairedCase> ps;
  for (int width : {320, 640}) {
    const int loops = width == 320 ? 10 : 4;
    for (Case c :
         {Case{width, Mode::tracking, Runner::serial, 0, 1}, Case{width, Mode::tracking, Runner::graph, 2, 1},
          Case{width, Mode::tracking, Runner::graph, 2, 1, width == 320 ? 1000.0 : 500.0}}) {
      c.loops = c.pace_fps > 0 ? 2 : loops;
      ps.push_back({c, 30});
    }
  }
  return ps;
}

// Keeps the medians of the repetitions (or the single runs) for the results table.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Row {
    double fps = 0, p50 = 0, p99 = 0, p999 = 0, p99_track = 0, track_share = 0, warmup = 0, lost = 0;
    std::map<std::string, double> counters;  // every counter of the run, by name
    double counter(const char* name) const {
      auto it = counters.find(name);
      return it == counters.end() ? 0.0 : it->second;
    }
  };
  std::map<std::string, Row> rows;
  int repetitions = 1;

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && repetitions <= 1;
      if (!median && !single) continue;
      std::string name = r.run_name.function_name;
      Row row;
      auto get = [&](const char* k) {
        auto it = r.counters.find(k);
        return it == r.counters.end() ? 0.0 : static_cast<double>(it->second);
      };
      row.fps = get("fps");
      row.p50 = get("p50_us");
      row.p99 = get("p99_us");
      row.p99_track = get("p99_track_us");
      row.track_share = get("track_share");
      row.p999 = get("p999_us");
      row.warmup = get("warmup");
      row.lost = get("lost");
      for (const auto& [k, v] : r.counters) row.counters[k] = static_cast<double>(v);
      rows[name] = row;
    }
  }
};

std::string results_table(const CollectingReporter& rep, int repetitions) {
  std::string t;
  t += "## Pipeline (bench/bench_pipeline)\n\n";
  t += fmt::format("Machine: {}\n\n", profiling::describe_machine());
  t += fmt::format(
      "Replay of simulated 200-frame recordings ({}), preloaded in memory; medians of {} repetitions, each "
      "of several passes with a fresh tracker. **tracking**: a recording where the target stays in view "
      "(a closed loop +-120 mm around the sweet spot); the frames before the first lock, and those that "
      "arrived while the lock's recognition frames were still in the graph (queued behind them when more "
      "than one token is in flight), are the warm-up (column `warm-up`, frames per pass), left out of every "
      "figure, throughput included (frames out between the first measured frame's output and the last's). "
      "**mixed**: the sweep-x recording, where the "
      "target leaves the view at both ends, every frame counted (recognition before the lock and after "
      "each exit). **recognition**: sweep-x with a 0 % recognition threshold (every frame runs both "
      "recognizers over every level). Latency per frame from arrival (capture) to output, from the latency "
      "records, in microseconds. Replay admits a frame as soon as a token is free, so with more than one "
      "token a frame's latency includes waiting behind the frames in flight. Thesis (320x240, 2004): 100 "
      "fps tracking, 9.2 fps recognition, 9 ms processing.\n\n",
      g_material.empty() ? "" : g_material.begin()->second.target, repetitions);
  t += "| size | mode | runner | fps | x serial | x thesis fps | p50 us | p99 us | p99 us, frames in TRACK | "
       "thesis 9 ms / p50 | share in TRACK | warm-up |\n";
  t += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::string paced, view, window;
  for (const Case& c : cases()) {
    auto it = rep.rows.find(case_name(c));
    if (it == rep.rows.end() || c.users > 0) continue;
    if (c.full_frame) {
      Case wc = c;
      wc.full_frame = false;
      auto w = rep.rows.find(case_name(wc));
      if (w == rep.rows.end()) continue;
      const auto& f = it->second;
      const auto& a = w->second;
      const bool small = c.width == 320;
      const double goal_fps = small ? 20000 : 6000, goal_p99 = small ? 250 : 500;
      window += fmt::format(
          "| {}x{} | {} | {} | {:.0f} | {:.0f} | {:.2f} | {:.0f} | {:.0f} | {:.2f} | {:.0f} ({}) | {:.0f} "
          "({}) |\n",
          c.width, c.width * 3 / 4, input_label(c), runner_label(c), f.fps, a.fps,
          f.fps > 0 ? a.fps / f.fps : 0.0, f.p99_track, a.p99_track,
          f.p99_track > 0 ? a.p99_track / f.p99_track : 0.0, goal_fps,
          a.fps >= goal_fps ? "met" : fmt::format("{:.2f}x", a.fps / goal_fps), goal_p99,
          a.p99_track <= goal_p99 ? "met" : fmt::format("{:.2f}x", a.p99_track / goal_p99));
      continue;
    }
    if (c.view) {
      Case without = c;
      without.view = false;
      auto w = rep.rows.find(case_name(without));
      if (w == rep.rows.end()) continue;
      const auto& a = w->second;
      const auto& b = it->second;
      view += fmt::format("| {}x{} | {} | {} | {:.0f} | {:.0f} | {:.3f} | {:.0f} | {:.0f} | {:.3f} |\n",
                          c.width, c.width * 3 / 4, input_label(c), runner_label(c), a.fps, b.fps,
                          a.fps > 0 ? b.fps / a.fps : 0.0, a.p99, b.p99, a.p99 > 0 ? b.p99 / a.p99 : 0.0);
      continue;
    }
    Case sc = c;
    sc.runner = Runner::serial;
    sc.tokens = 0;
    auto s = rep.rows.find(case_name(sc));
    const double serial_fps = s == rep.rows.end() ? 0 : s->second.fps;
    const auto& r = it->second;
    const std::string runner = runner_label(c);
    const std::string p99_track = r.track_share > 0 ? fmt::format("{:.0f}", r.p99_track) : std::string("-");
    if (c.pace_fps > 0) {
      paced += fmt::format(
          "| {}x{} | {:.0f} | {} | {:.0f} | {:.0f} | {:.0f} | {:.0f} | {} | {:.2f} | {:.1f} | {:.1f} |\n",
          c.width, c.width * 3 / 4, c.pace_fps, runner, r.fps, r.p50, r.p99, r.p999, p99_track, r.track_share,
          r.warmup, r.lost);
      continue;
    }
    const double thesis_fps = c.mode == Mode::recognition ? 9.2 : 100.0;
    t += fmt::format(
        "| {}x{} | {} | {} | {:.0f} | {:.2f} | {:.1f} | {:.0f} | {:.0f} | {} | {:.1f} | {:.2f} | {} |\n",
        c.width, c.width * 3 / 4, to_string(c.mode), runner, r.fps, serial_fps > 0 ? r.fps / serial_fps : 0.0,
        r.fps / thesis_fps, r.p50, r.p99, p99_track, r.p50 > 0 ? 9000.0 / r.p50 : 0.0, r.track_share,
        c.mode == Mode::tracking ? fmt::format("{:.1f}", r.warmup) : std::string("-"));
  }
  if (!paced.empty()) {
    t +=
        "\nPaced replay (tracking recording, warm-up left out): the frames are delivered at a camera's rate "
        "(frame k due k / rate after the first read; a late read gets the newest due frame, the older ones "
        "are lost) and the graph runs in live mode (a frame that finds no free token is dropped at the head; "
        "the reading thread, outside the arena, sleeps in read() between frames), so a frame's latency is "
        "its processing with no queue of replayed frames ahead of it. `lost`: frames per pass skipped by "
        "the source or dropped at the head.\n\n";
    t += "| size | rate fps | runner | fps | p50 us | p99 us | p99.9 us | p99 us, frames in TRACK | share in "
         "TRACK "
         "| warm-up | lost |\n";
    t += "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    t += paced;
  }
  if (!view.empty()) {
    t += "\nWith the live view (issue 16): the same tracking runs with the view's tap on the session (30 "
         "frames a second copied, reduced to at most 320 pixels wide and made into BMPs + JSON on a "
         "SCHED_IDLE thread, served on 127.0.0.1; no browser connected), against the runs without it in "
         "the same run. Goal: fps and p99 within 3 %.\n\n";
    t += "| size | input | runner | fps | fps, view | ratio | p99 us | p99 us, view | ratio |\n";
    t += "|---|---|---|---:|---:|---:|---:|---:|---:|\n";
    t += view;
  }
  if (!window.empty()) {
    t +=
        "\nWindow-only front end (issue 19): the tracking runs above (while the tracker is locked, shading, "
        "rectification and the two reductions only over what the tracker will read: the predicted search "
        "window at its level and the stereo band at level 0) against the same runs with the full-frame front "
        "end (tracker config `window_front_end: false`), in the same run. p99 of the frames in TRACK. Goals: "
        "20,000 fps and p99 250 us at 320x240, 6,000 fps and p99 500 us at 640x480 (met, or the window-only "
        "figure as a multiple of the goal).\n\n";
    t += "| size | input | runner | fps, full frame | fps, window | ratio | p99 us, full frame | p99 us, "
         "window | "
         "ratio | fps goal | p99 goal |\n";
    t += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    t += window;
  }
  return t;
}

// The live view's cost, paired (issue 16): the bm_view_paired cases.
std::string view_paired_table(const CollectingReporter& rep, int repetitions) {
  std::string rows;
  for (const PairedCase& pc : paired_cases()) {
    const Case& c = pc.c;
    auto it = rep.rows.find(paired_name(c));
    if (it == rep.rows.end()) continue;
    const auto get = [&](const char* n) { return it->second.counter(n); };
    const auto within = [](double lo, double hi) {
      return lo >= 0.97 && hi <= 1.03 ? "within 3 %" : hi < 0.97 || lo > 1.03 ? "outside 3 %" : "not shown";
    };
    rows += fmt::format(
        "| {}x{} | {} | {} | {:.0f} | {:.0f} | {:.0f} | {:.3f} [{:.3f}, {:.3f}] {} | {:.0f} | {:.0f} | "
        "{:.3f} "
        "[{:.3f}, {:.3f}] {} |\n",
        c.width, c.width * 3 / 4, input_label(c), runner_label(c), get("pairs"), get("fps"), get("fps_view"),
        get("fps_ratio"), get("fps_ratio_lo"), get("fps_ratio_hi"),
        c.pace_fps > 0 ? "(camera rate)" : within(get("fps_ratio_lo"), get("fps_ratio_hi")), get("p99_us"),
        get("p99_view_us"), get("p99_ratio"), get("p99_ratio_lo"), get("p99_ratio_hi"),
        within(get("p99_ratio_lo"), get("p99_ratio_hi")));
  }
  if (rows.empty()) return {};
  std::string t = "#### Paired runs (bench/bench_pipeline `/view_paired` cases)\n\n";
  t += fmt::format("Machine: {}\n\n", profiling::describe_machine());
  t += fmt::format(
      "Each case's passes run twice over in turn, without the view's tap and with it (which goes first "
      "alternates), each pass a fresh session over the 200-frame tracking recording played several times in "
      "a row (a closed loop: 2000 frames at 320x240, 800 at 640x480, 400 paced); fps (frames over "
      "seconds) and p99 (arrival -> output) of each arm's frames pooled over all its passes; in brackets the "
      "95 % interval of the ratio from 400 resamplings of the pairs of passes. Medians of {} repetitions "
      "(the interval's bounds: the medians of the repetitions' bounds). Goal: within 3 % (the interval "
      "inside 0.97-1.03).\n\n",
      repetitions);
  t += "| size | input | runner | pairs of passes | fps | fps, view | ratio [95 %] | p99 us | p99 us, view | "
       "ratio [95 %] |\n";
  t += "|---|---|---|---:|---:|---:|---|---:|---:|---|\n";
  return t + rows;
}

// Several users at once (issue 17 item 2): fps and p99 of two users against one, same run, same recording.
std::string users_table(const CollectingReporter& rep, int repetitions) {
  std::string rows;
  for (const Case& c : cases()) {
    if (c.users != 2) continue;
    Case one = c;
    one.users = 1;
    auto a = rep.rows.find(case_name(one)), b = rep.rows.find(case_name(c));
    if (a == rep.rows.end() || b == rep.rows.end()) continue;
    const auto &x = a->second, &y = b->second;
    const double ratio = x.fps > 0 ? y.fps / x.fps : 0.0;
    rows += fmt::format(
        "| {} | {:.0f} | {:.0f} | {:.2f} ({}) | {:.0f} | {:.0f} | {:.2f} | {:.2f} | {:.1f} | {:.1f} |\n",
        runner_label(c), x.fps, y.fps, ratio, ratio >= 0.5 ? "goal 0.5 met" : "under the 0.5 goal",
        x.p99_track, y.p99_track, x.p99_track > 0 ? y.p99_track / x.p99_track : 0.0, y.track_share, x.warmup,
        y.warmup);
  }
  if (rows.empty()) return {};
  std::string t = "## Several users at once (bench/bench_pipeline `/users` cases, issue 17 item 2)\n\n";
  t += fmt::format("Machine: {}\n\n", profiling::describe_machine());
  t += fmt::format(
      "320x240, a 200-frame recording of two trained users in view at once (ORL s11 and s12 of the shared "
      "data, later views than trained on, slow loops left and right of the sweet spot) and an untrained "
      "person between them, preloaded in memory; the same recording and database (both users) tracked with "
      "`--max-users 1` (one of them tracked, no recognition once locked) and `--max-users 2` (both), in "
      "the same run. Warm-up (until every track is locked) left out as in the tracking rows above; p99 of "
      "the frames in TRACK (every track locked). Medians of {} repetitions, each of 5 passes. Goal: two "
      "users at least half the one-user fps.\n\n",
      repetitions);
  t += "| runner | fps, 1 user | fps, 2 users | ratio | p99 us, 1 user | p99 us, 2 users | ratio | share in "
       "TRACK, "
       "2 users | warm-up, 1 | warm-up, 2 |\n";
  t += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  return t + rows;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  int scan_width = 0;
  std::vector<char*> args;
  g_work = fs::temp_directory_path() / "headtrack-bench-pipeline";
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else if (a.rfind("--scan-profile=", 0) == 0) {
      scan_width = std::stoi(a.substr(15));
    } else {
      args.push_back(argv[i]);
    }
  }
  if (scan_width > 0) {
    try {
      scan_profile(scan_width, 20, 3);
    } catch (const std::exception& e) {
      fmt::print(stderr, "bench_pipeline: {}\n", e.what());
      return 1;
    }
    return 0;
  }
  int n = static_cast<int>(args.size());
  for (const Case& c : cases()) {
    benchmark::RegisterBenchmark(case_name(c).c_str(), bm_pipeline, c)
        ->Iterations(1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  for (const PairedCase& pc : paired_cases()) {
    benchmark::RegisterBenchmark(paired_name(pc.c).c_str(), bm_view_paired, pc.c)
        ->Iterations(pc.iterations)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("view_tap/on_frame/not_due", bm_view_tap)->Args({0, 320});
  benchmark::RegisterBenchmark("view_tap/on_frame/due", bm_view_tap)->Args({1, 320})->Args({1, 640});
  benchmark::RegisterBenchmark("view_tap/publish", bm_view_publish)
      ->Arg(320)
      ->Arg(640)
      ->Unit(benchmark::kMicrosecond);
  for (const auto& [name, format] : {std::pair{"view_tap/encode_bmp", engine::view::ImageFormat::kBmp},
                                     std::pair{"view_tap/encode_jpeg", engine::view::ImageFormat::kJpeg}})
    benchmark::RegisterBenchmark(name, bm_view_encode, format)
        ->Args({320, 0})
        ->Args({640, 1})
        ->Args({640, 0})
        ->Unit(benchmark::kMicrosecond);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  CollectingReporter rep;
  int repetitions = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--benchmark_repetitions=", 0) == 0) repetitions = std::max(1, std::stoi(a.substr(24)));
  }
  rep.repetitions = repetitions;
  try {
    benchmark::RunSpecifiedBenchmarks(&rep);
    if (!results.empty()) {
      // Each section only when this run measured it (a --benchmark_filter run keeps the others).
      bool main_rows = false;
      for (const Case& c : cases())
        main_rows = main_rows || (c.users == 0 && rep.rows.count(case_name(c)) > 0);
      if (main_rows)
        headtrack::bench::write_results_section(results, "bench-pipeline", results_table(rep, repetitions));
      const std::string users = users_table(rep, repetitions);
      if (!users.empty()) headtrack::bench::write_results_section(results, "bench-pipeline-users", users);
      const std::string paired = view_paired_table(rep, repetitions);
      if (!paired.empty()) headtrack::bench::write_results_section(results, "bench-pipeline-view", paired);
      fmt::print("wrote {}\n", results);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_pipeline: {}\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
