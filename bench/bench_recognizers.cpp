// The two recognizers of the thesis side by side (issue 18): the SOM recognizers of chapter 5 and the
// modified LAMSTAR detector of chapter 6 locking on a trained user, on the same recordings: lock rate,
// wrong-face rate, time to (first) lock, time per 320x240 recognition frame, training time.
//
//   bench_recognizers [--results=bench/RESULTS.md] [--work=DIR] [Google Benchmark flags]
//
// Set-up (not timed; simulated through stages/sim into --work and reused from there): three users (the
// franck.mp4 video person; ORL subjects 33 and 12 as dummy heads) in two rooms (Middlebury cones, the
// background the project was developed on, and aloe, never used in tuning). Per user and room: the
// thesis's 512-frame training recording, an empty rig (the background snapshot), and two test
// recordings of 150 frames: a sweep across the view with three other people, and an exit (the user
// leaves the view on both sides and comes back) with two others.
// Measured:
//   training: `headtrack train` in process (train_user from the recording; --recognizer lamstar also
//     collects the face windows and trains both LAMSTAR networks on them and the snapshot), wall time
//     (one run per user and room; the machine is shared: the load is in the text);
//   tracking: the serial runner with the default tracker config, every frame evaluated against the
//     truth and label maps (eval::evaluate, as `headtrack eval`);
//   time per frame (Google Benchmark, medians of the repetitions, default 5): the tracker's work on one
//     recognition frame, both sides over all three levels (Tracker::reset, then process on the frame's
//     pyramids), on a frame of the sweep recording of the video person in front of cones.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <opencv2/core.hpp>

#include "engine/flow/bodies.hpp"
#include "engine/flow/memory_source.hpp"
#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "io/frame_source.hpp"
#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "sim_material.hpp"
#include "track/background.hpp"
#include "track/lamstar_recognizer.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;
using Clock = std::chrono::steady_clock;

constexpr int kTrainFrames = 512, kTestFrames = 150;
constexpr double kThesisSomTrainingS = 120, kThesisLamstarTrainingS = 300;

fs::path g_work;
bool g_remove_work = false;
std::string g_skip;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct UserRoom {
  std::string user, room;
  bool held_out = false;
  track::Profile profile;
  std::optional<track::LamstarTraining::Result> lamstar;
  std::optional<track::Background> background;
  double som_train_s = 0, lamstar_train_s = 0, lamstar_part_s = 0;
  std::vector<fs::path> tests;
};

struct Outcome {
  std::string recording, recognizer;
  bool held_out = false;
  eval::Evaluation e;
  int recognition_frames = 0;
  // The recognizer's own decisions: frames processed in RECOGNIZE mode that locked, by what they locked on.
  int locks = 0, wrong_locks = 0, nonface_locks = 0;
  // Re-acquisitions: from each frame where the target comes (back) into view, frames to a correct lock.
  std::vector<double> relock_frames;
  int never_relocked = 0;
};

// The lock decisions and re-acquisitions of one run (poses in frame order, one per truth frame).
void lock_stats(const eval::Truth& truth, const std::vector<track::Pose>& poses, Outcome& o) {
  size_t i = 0;
  bool was_visible = false;
  std::optional<size_t> waiting;  // the frame the target came into view, until a correct lock
  for (const auto& [frame, rows] : truth.frames) {
    const eval::TruthRow* t = truth.target(frame);
    const bool visible = t != nullptr && t->visible;
    const eval::Lock l = o.e.per_frame[i];
    if (i < poses.size() && poses[i].mode == track::Mode::kRecognize && poses[i].located) {
      ++o.locks;
      o.wrong_locks += l == eval::Lock::kWrongFace;
      o.nonface_locks += l == eval::Lock::kNonFace;
    }
    if (visible && !was_visible) waiting = i;
    if (waiting && l == eval::Lock::kCorrect) {
      o.relock_frames.push_back(static_cast<double>(i - *waiting));
      waiting.reset();
    }
    if (!visible && waiting) {
      ++o.never_relocked;  // left the view again before a correct lock
      waiting.reset();
    }
    was_visible = visible;
    ++i;
  }
  if (waiting) ++o.never_relocked;
}

struct Material {
  std::vector<UserRoom> users;
  std::vector<Outcome> outcomes;
  // The timed frame: the pyramids of one frame, the rig's Q.
  track::ImagePyramid left, right;
  cv::Mat q;
};
std::unique_ptr<Material> g_material;

sim::PersonConfig user_person(const fs::path& data, const std::string& user, int start) {
  sim::PersonConfig p = user == "video"
                            ? sim::video_person(data, start)
                            : sim::orl_person(std::stoi(user.substr(3)), user == "orl33" ? 1 : 3, data);
  p.name = "target";
  return p;
}

sim::Scene room_scene(const fs::path& data, const std::string& room, int frames, uint64_t seed) {
  sim::Scene s;
  s.frames = frames;
  s.seed = seed;
  s.background = sim::middlebury_background(room, data);
  s.sensor.noise_sigma = 1.5;
  return s;
}

std::unique_ptr<track::Tracker> make_tracker(const UserRoom& u, const track::Rig& rig, cv::Size size,
                                             bool lamstar) {
  auto t = std::make_unique<track::Tracker>(u.profile, track::TrackerConfig{}, rig.rectification.Q, size,
                                            u.background);
  if (lamstar) {
    t->set_recognizer(std::make_unique<track::LamstarRecognizer>(lamstar::Model(u.lamstar->left),
                                                                 lamstar::Model(u.lamstar->right)));
  }
  return t;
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
  const char* who = "bench_recognizers";
  auto m = std::make_unique<Material>();
  fs::create_directories(g_work);
  uint64_t seed = 40;
  for (const std::string room : {"cones", "aloe"}) {
    for (const std::string user : {"video", "orl33", "orl12"}) {
      UserRoom u;
      u.user = user;
      u.room = room;
      u.held_out = room != "cones";
      const std::string tag = user + "-" + room;
      sim::Scene train = room_scene(data, room, kTrainFrames, ++seed);
      train.people.push_back(user_person(data, user, 0));
      train.people.back().trajectory.kind = sim::TrajectoryConfig::Kind::Training;
      sim::validate(train, who);
      const fs::path rec = bench::ensure_recording(g_work / ("train-" + tag), train, who);
      sim::Scene empty = room_scene(data, room, 32, ++seed);
      sim::validate(empty, who);
      const fs::path erec = bench::ensure_recording(g_work / ("empty-" + room), empty, who);
      for (const std::string kind : {"sweep", "exit"}) {
        sim::Scene t = room_scene(data, room, kTestFrames, ++seed);
        t.people.push_back(user_person(data, user, 600));
        sim::TrajectoryConfig& tr = t.people.back().trajectory;
        const cv::Vec3d c = sim::sweet_spot(t.rig);
        if (kind == "sweep") {
          tr.kind = sim::TrajectoryConfig::Kind::Sweep;
          tr.from = c - cv::Vec3d(250, 0, 0);
          tr.to = c + cv::Vec3d(250, 0, 0);
          tr.period_s = 5;
        } else {
          tr.kind = sim::TrajectoryConfig::Kind::Exit;
          tr.axis = 'x';
          tr.period_s = 4;
        }
        for (auto& p : sim::other_people(kind == "sweep" ? 3 : 2, seed, t.rig, data))
          t.people.push_back(std::move(p));
        sim::validate(t, who);
        u.tests.push_back(bench::ensure_recording(g_work / (kind + "-" + tag), t, who));
      }
      // Training, as `headtrack train` does (SOM), and with --recognizer lamstar (both).
      {
        auto es = io::open_source(erec.string());
        track::Rig rig = track::open_rig(erec.string(), es->size(), std::nullopt, std::nullopt);
        u.background = track::take_background(*es, rig, 32);
      }
      track::TrainOptions o;
      o.user = "user";
      o.left = track::parse_ellipse(sim::first_target_ellipse(rec));
      {
        const auto t0 = Clock::now();
        auto source = io::open_source(rec.string());
        track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
        u.profile = track::train_user(*source, rig, o);
        u.som_train_s = seconds_since(t0);
      }
      {
        const auto t0 = Clock::now();
        auto source = io::open_source(rec.string());
        track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
        track::LamstarTraining lt(o.left.size, lamstar::LamstarParams{});
        o.on_frame = lt.hook();
        benchmark::DoNotOptimize(track::train_user(*source, rig, o));
        u.lamstar.emplace(lt.train(*u.background));
        u.lamstar_train_s = seconds_since(t0);
        u.lamstar_part_s = u.lamstar->seconds;
      }
      std::fprintf(stderr, "%s: trained %s: SOM %.1f s, SOM + LAMSTAR %.1f s\n", who, tag.c_str(),
                   u.som_train_s, u.lamstar_train_s);
      m->users.push_back(std::move(u));
    }
  }
  // Tracking.
  for (const UserRoom& u : m->users) {
    for (const fs::path& rec : u.tests) {
      const eval::Truth truth = eval::read_truth_csv(rec / "truth.csv");
      for (bool lam : {false, true}) {
        auto source = io::open_source(rec.string());
        track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
        auto tracker = make_tracker(u, rig, source->size(), lam);
        std::vector<track::Pose> poses;
        int recognitions = 0;
        engine::flow::Outputs out;
        out.on_pose = [&](const engine::flow::FrameWork& w) {
          poses.push_back(w.pose);
          recognitions += w.pose.mode == track::Mode::kRecognize;
        };
        engine::flow::run_serial(*source, rig, *tracker, out);
        eval::LabelMaps labels(rec / "labels", {truth.rig.width, truth.rig.height});
        Outcome o;
        o.recording = rec.filename().string();
        o.recognizer = lam ? "LAMSTAR" : "SOM";
        o.held_out = u.held_out;
        o.e = eval::evaluate(truth, poses, &labels);
        o.recognition_frames = recognitions;
        lock_stats(truth, poses, o);
        m->outcomes.push_back(std::move(o));
      }
    }
  }
  // The timed frame.
  const fs::path rec = m->users.front().tests.front();
  auto source = io::open_source(rec.string());
  track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
  cv::Mat l, r, sl, sr;
  io::FrameInfo info;
  source->read(l, r, info);
  rig.left->process(rig.left->shade(l, sl), m->left);
  rig.right->process(rig.right->shade(r, sr), m->right);
  for (auto& lv : m->left.level) lv = lv.clone();
  for (auto& lv : m->right.level) lv = lv.clone();
  m->q = rig.rectification.Q.clone();
  g_material = std::move(m);
  return g_material.get();
}

struct FrameTime {
  double wall_ms = 0, cpu_ms = 0;
};
std::map<std::string, FrameTime> g_frame_ms;

class Reporter : public benchmark::ConsoleReporter {
 public:
  int repetitions = 5;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!median && !(r.run_type == Run::RT_Iteration && repetitions <= 1)) continue;
      g_frame_ms[r.run_name.function_name.substr(std::string("recognition_frame/").size())] = {
          r.GetAdjustedRealTime(), r.GetAdjustedCPUTime()};
    }
  }
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

std::string summary_row(const Material& m, const std::string& recognizer, int split) {
  int frames = 0, visible = 0, correct_visible = 0, located_visible = 0, wrong = 0, nonface = 0,
      recognitions = 0;
  int n = 0, locks = 0, wrong_locks = 0, nonface_locks = 0, never = 0;
  std::vector<double> relock;
  for (const Outcome& o : m.outcomes) {
    if (o.recognizer != recognizer || (split == 0 && o.held_out) || (split == 1 && !o.held_out)) continue;
    ++n;
    frames += o.e.frames;
    visible += o.e.target_visible;
    correct_visible += o.e.correct_visible;
    located_visible += o.e.located_visible;
    wrong += o.e.wrong_face;
    nonface += o.e.non_face;
    recognitions += o.recognition_frames;
    locks += o.locks;
    wrong_locks += o.wrong_locks;
    nonface_locks += o.nonface_locks;
    never += o.never_relocked;
    relock.insert(relock.end(), o.relock_frames.begin(), o.relock_frames.end());
  }
  const char* what = split == 0 ? "cones (development)" : split == 1 ? "aloe (held out)" : "all";
  return fmt::format(
      "| {} | {} | {} | {} | {:.1f} % | {:.1f} % | {:.2f} % | {:.2f} % | {} | {} ({:.0f} %) | {} | {} / {}{} "
      "| {} |\n",
      recognizer, what, n, frames, visible ? 100.0 * correct_visible / visible : 0.0,
      located_visible ? 100.0 * correct_visible / located_visible : 0.0,
      frames ? 100.0 * wrong / frames : 0.0, frames ? 100.0 * nonface / frames : 0.0, locks, wrong_locks,
      locks ? 100.0 * wrong_locks / locks : 0.0, nonface_locks,
      relock.empty() ? std::string("-") : fmt::format("{:g}", median_of(relock)),
      relock.empty() ? std::string("-")
                     : fmt::format("{:g}", *std::max_element(relock.begin(), relock.end())),
      never ? fmt::format(" ({} never)", never) : std::string(), recognitions);
}

std::string report(const Material& m, int repetitions, const std::string& load_before) {
  std::string t = "## SOM and LAMSTAR recognizers (bench/bench_recognizers)\n\n";
  t += fmt::format("Machine: {}. Load average (1, 5, 15 min) before the run: {}; after: {}.\n\n",
                   profiling::describe_machine(), load_before, bench::load_average());
  t +=
      "Three users (the video person; ORL subjects 33 and 12 as dummy heads) in two rooms (Middlebury cones, "
      "where the project was developed, and aloe, never used in tuning); per user and room the thesis's "
      "512-frame training recording, the background snapshot of the empty rig, and two 150-frame test "
      "recordings (a sweep with three other people; an exit from the view on both sides and back, with two "
      "others). Tracked with the serial runner and the default tracker config; the TRACK mode is the SOM "
      "detector and tracker for both. Measures as `headtrack eval` defines them: lock rate = correct locks / "
      "target-visible frames (5.3.4's tracker performance rate), correct-lock rate = correct / located "
      "target-visible frames, wrong-face and non-face rates of all frames (a lock held on someone else after "
      "the user left is the TRACK mode's, the same networks for both). The recognizers' own part: \"locks\" "
      "are the frames processed in RECOGNIZE mode that locked, with how many of them locked on another "
      "person "
      "or on no face (the thesis's recognizer-only error, 5.3.2); time to lock: from each frame where the "
      "user "
      "comes into view (the first, and each return) to the first correct lock, median and worst over every "
      "such moment (\"never\": gone again first, or the recording ended).\n\n";
  t +=
      "| recognizer | room | recordings | frames | lock rate | correct-lock rate | wrong-face rate | "
      "non-face rate | "
      "locks | on a wrong face | on no face | time to lock, frames (median / worst) | recognition frames |\n";
  t += "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string r : {"SOM", "LAMSTAR"})
    for (int split = 0; split < 3; ++split) t += summary_row(m, r, split);
  std::vector<double> som, lam, lam_part;
  for (const UserRoom& u : m.users) {
    som.push_back(u.som_train_s);
    lam.push_back(u.lamstar_train_s);
    lam_part.push_back(u.lamstar_part_s);
  }
  const FrameTime so = g_frame_ms.count("SOM") ? g_frame_ms.at("SOM") : FrameTime{};
  const FrameTime la = g_frame_ms.count("LAMSTAR") ? g_frame_ms.at("LAMSTAR") : FrameTime{};
  t += fmt::format(
      "\n**Time** (the same machine and run). One recognition frame, 320x240, both cameras, three levels, "
      "one "
      "thread (Google Benchmark, median of {} repetitions of 3; wall clock, and the thread's CPU time, which "
      "the load inflates least): SOM {:.1f} ms ({:.1f} ms CPU), LAMSTAR {:.1f} ms ({:.1f} ms CPU): {:.1f}x "
      "the "
      "SOM's CPU time. Thesis: 9.2 fps recognition for the SOM system ({:.0f} ms: {:.1f}x our SOM's CPU "
      "time), "
      "0.5 fps for its LAMSTAR detector scanning a whole 640x480 frame (2000 ms) and 16 fps with its "
      "prediction (62 ms). Training (median of the six user-room pairs, wall clock, the 512 frames read from "
      "PNG as `headtrack train` does): SOM {:.1f} s ({:.0f}x under the thesis's 120 s); SOM + LAMSTAR "
      "(`train "
      "--recognizer lamstar`) {:.1f} s, of which the LAMSTAR part (windows, background windows, both "
      "networks) "
      "{:.1f} s ({:.0f}x under the thesis's five minutes).\n\n",
      repetitions, so.wall_ms, so.cpu_ms, la.wall_ms, la.cpu_ms, so.cpu_ms > 0 ? la.cpu_ms / so.cpu_ms : 0.0,
      1000 / 9.2, so.cpu_ms > 0 ? 1000 / 9.2 / so.cpu_ms : 0.0, median_of(som),
      kThesisSomTrainingS / median_of(som), median_of(lam), median_of(lam_part),
      kThesisLamstarTrainingS / median_of(lam_part));
  t += "Per recording:\n\n| recording | recognizer | lock rate | correct | wrong face | no face | locks "
       "(wrong, "
       "no face) | time to lock, frames |\n";
  t += "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const Outcome& o : m.outcomes) {
    std::string relock;
    for (double f : o.relock_frames) relock += fmt::format("{}{:g}", relock.empty() ? "" : ", ", f);
    if (o.never_relocked) relock += fmt::format("{}{} never", relock.empty() ? "" : ", ", o.never_relocked);
    t += fmt::format("| {} | {} | {:.1f} % | {} | {} | {} | {} ({}, {}) | {} |\n", o.recording, o.recognizer,
                     o.e.tracker_performance ? 100 * *o.e.tracker_performance : 0.0, o.e.correct,
                     o.e.wrong_face, o.e.non_face, o.locks, o.wrong_locks, o.nonface_locks,
                     relock.empty() ? "-" : relock);
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  std::vector<char*> args;
  int repetitions = 5;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else {
      if (a.rfind("--benchmark_repetitions=", 0) == 0) repetitions = std::max(1, std::stoi(a.substr(24)));
      args.push_back(argv[i]);
    }
  }
  if (g_work.empty()) {
    g_work = fs::temp_directory_path() /
             fmt::format("headtrack-bench-recognizers-{}", static_cast<long long>(::getpid()));
    g_remove_work = true;
  }
  const std::string load_before = bench::load_average();
  cv::setNumThreads(1);  // the serial runner's OpenCV calls on one thread too
  int rc = 0;
  try {
    Material* m = material();
    for (const std::string r : {"SOM", "LAMSTAR"}) {
      benchmark::RegisterBenchmark(
          ("recognition_frame/" + r).c_str(),
          [m, r](benchmark::State& st) {
            if (m == nullptr) {
              st.SkipWithError(g_skip.c_str());
              return;
            }
            const UserRoom& u = m->users.front();
            auto t = std::make_unique<track::Tracker>(u.profile, track::TrackerConfig{}, m->q,
                                                      m->left.level[0].size(), u.background);
            if (r == "LAMSTAR")
              t->set_recognizer(std::make_unique<track::LamstarRecognizer>(lamstar::Model(u.lamstar->left),
                                                                           lamstar::Model(u.lamstar->right)));
            int64_t id = 0;
            for (auto _ : st) {
              t->reset();
              const auto t0 = Clock::now();
              benchmark::DoNotOptimize(t->process(id++, m->left, m->right));
              st.SetIterationTime(seconds_since(t0));
            }
          })
          ->Iterations(3)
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
      fmt::print(stderr, "bench_recognizers: skipped: {}\n", g_skip);
    } else {
      const std::string t = report(*m, repetitions, load_before);
      fmt::print("\n{}", t);
      if (!results.empty()) {
        bench::write_results_section(results, "bench-recognizers", t);
        fmt::print("wrote {}\n", results);
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_recognizers: {}\n", e.what());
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
