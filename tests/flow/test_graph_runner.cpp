// The flow graph against the serial runner: the same poses bit for bit on several simulated
// recordings, whatever the number of threads and frames in flight; live mode's drops at the head are
// counted with their reason and every frame is either processed or counted; slots are reused (no
// allocation per frame after warm-up). Runs under TSan in CI (label threads).
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "engine/core/latency_log.hpp"
#include "engine/flow/bodies.hpp"
#include "engine/flow/graph_runner.hpp"
#include "engine/flow/memory_source.hpp"
#include "engine/flow/region_feedback.hpp"
#include "profiling/latency_log.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/pose_compare.hpp"
#include "support/test_support.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"

namespace headtrack::engine::flow {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

class GraphRunner : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    const std::string face = sim::write_blob_face(root).string() + "@0,0,100,120";
    auto sim = [&](const std::string& name, const std::string& args) {
      const auto r = test::run_command(q(test::headtrack_binary()) + " simulate --out " + q(root / name) +
                                       " --target image:" + face + " --noise 1 " + args);
      ASSERT_EQ(r.status, 0) << r.output;
    };
    sim("train", "--trajectory training --frames 128 --seed 1");
    sim("sweep", "--trajectory sweep-x --frames 100 --seed 2");
    sim("exit", "--trajectory exit-x --frames 100 --seed 3");
    sim("static", "--trajectory static --frames 60 --seed 4");
    // Trained in process (128 frames keep the test fast; the profile files want the thesis's 512).
    auto train = io::open_source((root / "train").string());
    track::Rig rig = track::open_rig((root / "train").string(), train->size(), std::nullopt, std::nullopt);
    track::TrainOptions opt;
    opt.user = "blob";
    opt.frames = 128;
    opt.left = track::parse_ellipse(sim::first_target_ellipse(root / "train"));
    profile_ = new track::Profile(track::train_user(*train, rig, opt));
  }
  static void TearDownTestSuite() {
    delete profile_;
    profile_ = nullptr;
    delete dir_;
    dir_ = nullptr;
  }

  struct Run {
    std::vector<track::Pose> poses;
    RunStats stats;
    GraphStats graph;
  };

  // One run over `recording` with a fresh rig and tracker; graph options, or the serial runner.
  // `setup`, when given, sees the tracker before the run.
  static Run run(const std::string& recording, const std::optional<GraphOptions>& graph,
                 io::FrameSource* source_override = nullptr, Outputs* extra = nullptr,
                 const std::function<void(track::Tracker&)>& setup = {}) {
    const fs::path rec = dir_->path() / recording;
    auto file_source = io::open_source(rec.string());
    io::FrameSource& source = source_override != nullptr ? *source_override : *file_source;
    track::Rig rig = track::open_rig(rec.string(), source.size(), std::nullopt, std::nullopt);
    track::Tracker tracker(*profile_, track::TrackerConfig{}, rig.rectification.Q, source.size());
    if (setup) setup(tracker);
    Run result;
    Outputs out;
    if (extra != nullptr) out = *extra;
    auto chained = out.on_pose;
    out.on_pose = [&](const FrameWork& w) {
      result.poses.push_back(w.pose);
      if (chained) chained(w);
    };
    if (graph) {
      result.graph = run_graph(source, rig, tracker, out, *graph);
      result.stats = result.graph;
    } else {
      result.stats = run_serial(source, rig, tracker, out);
    }
    return result;
  }

  static test::TempDir* dir_;
  static track::Profile* profile_;
};

test::TempDir* GraphRunner::dir_ = nullptr;
track::Profile* GraphRunner::profile_ = nullptr;

using test::expect_identical;
using test::same_bits;

TEST_F(GraphRunner, GivesTheSerialRunnersPosesBitForBitOnSeveralRecordings) {
  int tracked = 0, recognized = 0;
  for (const std::string rec : {"sweep", "exit", "static"}) {
    const Run serial = run(rec, std::nullopt);
    ASSERT_FALSE(serial.poses.empty()) << rec;
    for (const auto& p : serial.poses) (p.mode == track::Mode::kTrack ? tracked : recognized)++;
    for (const auto& [threads, tokens] : {std::pair{2, 4}, std::pair{1, 1}, std::pair{4, 2}}) {
      GraphOptions o;
      o.threads = threads;
      o.tokens = tokens;
      const Run graph = run(rec, o);
      const std::string what =
          rec + " threads " + std::to_string(threads) + " tokens " + std::to_string(tokens);
      expect_identical(serial.poses, graph.poses, what);
      EXPECT_EQ(graph.stats.frames, serial.stats.frames) << what;
      EXPECT_EQ(graph.graph.dropped_total(), 0) << what << ": replay drops nothing";
      // A fixed pool, reused: one slot per token plus the one the head holds, every frame in a slot.
      EXPECT_EQ(graph.graph.slots, tokens + 1) << what;
      EXPECT_EQ(graph.graph.slot_acquisitions, graph.stats.frames) << what;
      EXPECT_EQ(graph.graph.buffer_reallocations, 0) << what;
    }
  }
  // Both modes went through the comparison (the blob face locks and is lost again on exit-x).
  std::printf("frames compared: %d in tracking mode, %d in recognition mode\n", tracked, recognized);
  EXPECT_GT(tracked, 0);
  EXPECT_GT(recognized, 0);
}

// A live camera whose frames keep coming while the pipeline is busy: the output of frame 0 is held
// until the camera has delivered `hold_until` frames, so with one token those frames find none.
class HeldCamera : public io::FrameSource {
 public:
  HeldCamera(io::FrameSource& frames, int64_t hold_until) : frames_(frames), hold_until_(hold_until) {}
  cv::Size size() const override { return frames_.size(); }
  double fps() const override { return frames_.fps(); }
  int64_t frame_count() const override { return -1; }
  std::string describe() const override { return "held camera"; }
  bool read(cv::Mat& l, cv::Mat& r, io::FrameInfo& info) override {
    const bool ok = frames_.read(l, r, info);
    if (ok) {
      std::lock_guard lock(mutex_);
      ++delivered_;
      changed_.notify_all();
    }
    return ok;
  }
  // Called from the output node: waits (bounded) until the camera delivered enough frames.
  void hold() {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::seconds(30), [&] { return delivered_ >= hold_until_; });
  }

 private:
  io::FrameSource& frames_;
  int64_t hold_until_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int64_t delivered_ = 0;
};

// The feedback edge (Outputs::regions, a node after the output): the graph feeds every frame's pose to
// the region planner in frame order, as the serial runner does, so it asks the cameras for the regions a
// planner fed the serial run's poses in order asks for. Out of order, the planner's velocity (and so the
// regions, their moves and restarts) would differ.
TEST_F(GraphRunner, RegionFeedbackSeesEveryPoseInFrameOrder) {
  auto src = io::open_source((dir_->path() / "sweep").string());
  capture::RoiPlannerOptions po;
  po.frame = src->size();
  po.margin_px = 6;
  po.lead_frames = 3;
  po.min_disparity = 10;
  po.max_disparity = 60;
  const Run serial = run("sweep", std::nullopt);
  capture::RegionRequests reference{capture::RoiPlanner(po)};
  std::optional<capture::StereoRegions> last;
  for (const auto& p : serial.poses)
    if (auto change = reference.observe(face_observation(p))) last = change;
  ASSERT_GT(reference.stats().changes, 3) << "the sweep should move the regions";
  ASSERT_TRUE(last);
  for (const GraphOptions& o : {GraphOptions{RunMode::replay, 4, 2}, GraphOptions{RunMode::replay, 1, 1}}) {
    SCOPED_TRACE(std::to_string(o.tokens) + " tokens");
    RegionFeedback feedback{capture::RoiPlanner(po)};
    Outputs extra;
    extra.regions = &feedback;
    const Run graph = run("sweep", o, nullptr, &extra);
    expect_identical(serial.poses, graph.poses, "with region feedback");
    EXPECT_EQ(feedback.stats().changes, reference.stats().changes);
    EXPECT_EQ(feedback.stats().moves, reference.stats().moves);
    EXPECT_EQ(feedback.stats().full_frame_returns, reference.stats().full_frame_returns);
    const auto pending = feedback.take();  // nobody took them during the run: the newest change waits
    ASSERT_TRUE(pending);
    EXPECT_EQ(*pending, *last);
    EXPECT_FALSE(feedback.take()) << "a change is handed over once";
  }
}

TEST_F(GraphRunner, LiveDropsAtTheHeadAreCountedWithTheirReason) {
  const fs::path rec = dir_->path() / "sweep";
  auto file = io::open_source(rec.string());
  MemorySource frames(*file);
  const int64_t total = frames.frame_count();
  HeldCamera camera(frames, 8);
  const fs::path log_file = dir_->path() / "live_latency.csv";
  LatencyLogOptions lo;
  lo.run_mode = RunMode::live;
  LatencyLogWriter log(log_file, lo);
  Outputs extra;
  extra.latency = &log;
  extra.on_pose = [&](const FrameWork& w) {
    if (w.info.frame_id == 0) camera.hold();
  };
  GraphOptions o;
  o.run_mode = RunMode::live;
  o.tokens = 1;
  o.threads = 2;
  const Run live = run("sweep", o, &camera, &extra);
  log.close();

  const int64_t dropped = live.graph.dropped[static_cast<size_t>(DropReason::no_token)];
  EXPECT_GE(dropped, 7) << "frames 1..7 came while frame 0 held the only token";
  EXPECT_EQ(live.graph.dropped_total(), dropped) << "no_token is the only reason here";
  EXPECT_EQ(live.stats.frames + dropped, total) << "every frame processed or counted as dropped";
  EXPECT_EQ(live.graph.slots, 1);
  EXPECT_EQ(live.graph.buffer_reallocations, 0);

  // The log holds every frame once: processed ones with their mode, dropped ones with the reason.
  const profiling::LatencyLog parsed = profiling::read_latency_log(log_file);
  ASSERT_EQ(static_cast<int64_t>(parsed.records.size()), total);
  std::set<int64_t> ids;
  int64_t logged_drops = 0;
  for (const auto& r : parsed.records) {
    ids.insert(r.frame_id);
    if (r.drop == DropReason::no_token) {
      ++logged_drops;
      EXPECT_EQ(r.mode, Mode::none);
      EXPECT_NE(r.arrival_ns, kNoTime);
    } else {
      EXPECT_EQ(r.drop, DropReason::none);
      EXPECT_NE(r.mode, Mode::none);
      EXPECT_NE(r.output_ns, kNoTime);
      EXPECT_GE(r.output_ns, r.arrival_ns);
    }
  }
  EXPECT_EQ(logged_drops, dropped);
  EXPECT_EQ(static_cast<int64_t>(ids.size()), total);
  // Processed frames come out in frame order.
  for (size_t i = 1; i < live.poses.size(); ++i)
    EXPECT_LT(live.poses[i - 1].frame_id, live.poses[i].frame_id);
}

// A source that serves frames and then fails: at frame `throw_at` it throws InputError, or from frame
// bad_at on hands out frames of the wrong size (the left one), which the front end rejects inside the
// graph. Bad frames keep coming, `period` apart, until one gets in (live mode drops any frame that
// finds no free token, however slow the build: TSan) or 1000 of them were served.
class FailingSource : public io::FrameSource {
 public:
  FailingSource(io::FrameSource& inner, int64_t throw_at, int64_t bad_at, std::chrono::microseconds period)
      : inner_(inner), throw_at_(throw_at), bad_at_(bad_at), period_(period) {}
  cv::Size size() const override { return inner_.size(); }
  double fps() const override { return inner_.fps(); }
  int64_t frame_count() const override { return -1; }
  std::string describe() const override { return "failing:" + inner_.describe(); }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override {
    if (period_.count() > 0) std::this_thread::sleep_for(period_);
    if (n_ == throw_at_) throw io::InputError("failing source: frame " + std::to_string(n_));
    if (bad_at_ >= 0 && n_ >= bad_at_) {
      if (n_ >= bad_at_ + 1000) return false;
      left = cv::Mat(7, 5, CV_8UC1, cv::Scalar(0));
      right = cv::Mat(size(), CV_8UC1, cv::Scalar(0));
      info.frame_id = n_++;
      return true;
    }
    if (!inner_.read(left, right, info)) return false;
    ++n_;
    return true;
  }

 private:
  io::FrameSource& inner_;
  int64_t throw_at_, bad_at_;
  std::chrono::microseconds period_;
  int64_t n_ = 0;
};

TEST_F(GraphRunner, AFailureEndsTheRunWithItsErrorInReplayAndLive) {
  for (const RunMode mode : {RunMode::replay, RunMode::live}) {
    for (const bool in_node : {false, true}) {
      SCOPED_TRACE(std::string(mode == RunMode::live ? "live" : "replay") +
                   (in_node ? ", a bad frame in the graph" : ", the source throws"));
      auto file = io::open_source((dir_->path() / "sweep").string());
      MemorySource frames(*file);
      FailingSource failing(frames, in_node ? -1 : 12, in_node ? 12 : -1,
                            std::chrono::microseconds(mode == RunMode::live ? 2000 : 0));
      GraphOptions o;
      o.run_mode = mode;
      o.tokens = 2;
      o.threads = 2;
      EXPECT_ANY_THROW(run("sweep", o, &failing));  // and returns: a hang fails by the test's timeout
    }
  }
}

TEST_F(GraphRunner, WorkerPriorityHoldsWhileTheThreadsWorkInTheGraph) {
  {
    sched_param probe{};
    probe.sched_priority = 1;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &probe) != 0)
      HEADTRACK_MISSING() << "SCHED_FIFO refused here (not root): the worker priority cannot be checked";
    probe.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &probe);
  }
  Outputs extra;
  std::atomic<int> fifo{0}, other{0};
  extra.on_pose = [&](const FrameWork&) {
    int policy = 0;
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &policy, &sp);
    (policy == SCHED_FIFO && sp.sched_priority == 3 ? fifo : other).fetch_add(1);
  };
  GraphOptions o;
  o.tokens = 2;
  o.threads = 2;
  o.worker_priority = 3;
  const Run r = run("static", o, nullptr, &extra);
  EXPECT_EQ(other.load(), 0) << "every output ran on a thread at the worker priority";
  EXPECT_EQ(fifo.load(), static_cast<int>(r.poses.size()));
  int policy = -1;
  sched_param sp{};
  pthread_getschedparam(pthread_self(), &policy, &sp);
  EXPECT_EQ(policy, SCHED_OTHER) << "the caller's policy is back after the run";
}

// Recognition apart from the frames (deferred_recognition.hpp), its two halves without a graph: the lock
// recognize_lock finds on a frame is process()'s lock on it, and adopt() on the next frame tracks it
// as process() tracks the frame after a recognition frame; a deferring tracker never recognizes itself.
TEST_F(GraphRunner, RecognitionApartFindsTheLockOfTheFrameAndTracksFromIt) {
  int valid = 0;
  for (const std::string rec : {"sweep", "static"}) {
    SCOPED_TRACE(rec);
    auto source = io::open_source((dir_->path() / rec).string());
    track::Rig rig =
        track::open_rig((dir_->path() / rec).string(), source->size(), std::nullopt, std::nullopt);
    track::Tracker in_frame(*profile_, track::TrackerConfig{}, rig.rectification.Q, source->size());
    track::Tracker apart(*profile_, track::TrackerConfig{}, rig.rectification.Q, source->size());
    apart.set_defer_recognition(true);
    std::array<FrameWork, 2> w;
    for (FrameWork& f : w) {
      ASSERT_TRUE(capture(*source, f));
      front_end(*rig.left, true, f);
      front_end(*rig.right, false, f);
    }
    const track::Pose locked = in_frame.process(0, w[0].left, w[0].right);
    ASSERT_TRUE(locked.located) << "the blob face locks on the first frame";
    const track::Pose deferred = apart.process(0, w[0].left, w[0].right);
    EXPECT_FALSE(deferred.located);
    EXPECT_EQ(deferred.mode, track::Mode::kRecognize);
    EXPECT_EQ(deferred.evaluations, 0u) << "a deferring tracker does not recognize";
    EXPECT_EQ(apart.mode(), track::Mode::kRecognize);

    const track::Tracker::Lock lock =
        apart.recognize_lock(0, w[0].left, w[0].right, apart.recognition_hint());
    ASSERT_TRUE(lock.found);
    EXPECT_EQ(lock.frame_id, 0);
    EXPECT_EQ(lock.side, locked.side);
    EXPECT_EQ(lock.level, locked.level);
    EXPECT_EQ(lock.confidence, locked.confidence);
    EXPECT_EQ(lock.evaluations, locked.evaluations);
    EXPECT_EQ(apart.mode(), track::Mode::kRecognize) << "recognize_lock touches no track";

    const track::Pose next = in_frame.process(1, w[1].left, w[1].right);
    const track::Pose adopted = apart.adopt(1, lock, w[1].left, w[1].right);
    ASSERT_TRUE(next.located);
    ASSERT_TRUE(adopted.located);
    EXPECT_EQ(adopted.mode, track::Mode::kTrack);
    EXPECT_EQ(apart.mode(), track::Mode::kTrack);
    EXPECT_EQ(adopted.side, next.side);
    EXPECT_EQ(adopted.level, next.level);
    EXPECT_EQ(adopted.centre, next.centre) << "the same window as the frame after a recognition frame";
    EXPECT_EQ(adopted.confidence, next.confidence);
    EXPECT_EQ(adopted.valid, next.valid);
    EXPECT_EQ(adopted.stereo, next.stereo);
    if (adopted.valid && next.valid) {
      EXPECT_NEAR(cv::norm(adopted.raw_mm - next.raw_mm), 0.0, 1.0) << "the same stereo match, within 1 mm";
    }
    valid += adopted.valid;

    // A lock that found nothing leaves the tracker recognizing.
    track::Tracker fresh(*profile_, track::TrackerConfig{}, rig.rectification.Q, source->size());
    fresh.set_defer_recognition(true);
    const track::Pose none = fresh.adopt(1, track::Tracker::Lock{}, w[1].left, w[1].right);
    EXPECT_FALSE(none.located);
    EXPECT_EQ(fresh.mode(), track::Mode::kRecognize);
  }
  EXPECT_GT(valid, 0) << "a 3D position compared on one recording at least";
}

// A recognizer that holds its first recognition until the graph has output `wait_for` frames pending
// (while it ran), then answers `lock`'s candidate; bounded: after 60 s it gives up and says so (the
// frames were held behind it), so the test fails instead of hanging.
class HeldRecognizer : public track::Recognizer {
 public:
  HeldRecognizer(const track::Tracker::Lock& lock, int wait_for) : wait_for_(wait_for) {
    track::SideCandidate& c = lock.side == track::Side::kLeft ? l_ : r_;
    c.found = true;
    c.level = lock.level;
    c.position = lock.position;
    c.sad = 1;
    c.confidence = lock.confidence;
  }
  void recognize(const track::ImagePyramid&, const track::ImagePyramid&, const track::TaskRunner&,
                 track::SideCandidate& l, track::SideCandidate& r) override {
    {
      std::unique_lock lock(mutex_);
      if (calls_++ == 0)
        held_ok_ = changed_.wait_for(lock, std::chrono::seconds(60), [&] { return pending_ >= wait_for_; });
      released_ = true;
    }
    l = l_;
    r = r_;
  }
  void saw_pending() {
    const std::lock_guard lock(mutex_);
    ++pending_;
    changed_.notify_all();
  }
  bool released() {
    const std::lock_guard lock(mutex_);
    return released_;
  }
  bool held_ok() {
    const std::lock_guard lock(mutex_);
    return held_ok_;
  }

 private:
  track::SideCandidate l_, r_;
  int wait_for_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int calls_ = 0, pending_ = 0;
  bool released_ = false, held_ok_ = false;
};

// The tracker owns its recognizer: this one lends it another that the test keeps.
class LentRecognizer : public track::Recognizer {
 public:
  explicit LentRecognizer(track::Recognizer& r) : r_(r) {}
  void recognize(const track::ImagePyramid& left, const track::ImagePyramid& right,
                 const track::TaskRunner& run, track::SideCandidate& l, track::SideCandidate& r) override {
    r_.recognize(left, right, run, l, r);
  }

 private:
  track::Recognizer& r_;
};

// A live camera over a recording played in a loop, a frame every `period`, that ends `after` frames
// after `done()` first says true (or at 5000 frames).
class LoopCamera : public io::FrameSource {
 public:
  LoopCamera(MemorySource& frames, std::chrono::microseconds period, std::function<bool()> done, int after)
      : frames_(frames), period_(period), done_(std::move(done)), after_(after) {}
  cv::Size size() const override { return frames_.size(); }
  double fps() const override { return frames_.fps(); }
  int64_t frame_count() const override { return -1; }
  std::string describe() const override { return "loop camera"; }
  bool read(cv::Mat& l, cv::Mat& r, io::FrameInfo& info) override {
    if (read_ >= 5000) return false;
    if (left_ < 0 && done_()) left_ = after_;
    if (left_ == 0) return false;
    if (left_ > 0) --left_;
    std::this_thread::sleep_for(period_);
    if (!frames_.read(l, r, info)) {
      frames_.rewind();
      if (!frames_.read(l, r, info)) return false;
    }
    info.frame_id = read_++;
    return true;
  }
  int64_t read() const { return read_; }

 private:
  MemorySource& frames_;
  std::chrono::microseconds period_;
  std::function<bool()> done_;
  int after_;
  int left_ = -1;
  int64_t read_ = 0;
};

// Live, the frames behind a recognition frame go out while it runs (pending), the first frame after it
// adopts its lock and is tracked, and every frame is accounted for: processed (in frame order, in the
// log with its mode) or dropped at the head with its reason. The recognition is held until three frames
// came out pending, so this never depends on how fast anything ran.
TEST_F(GraphRunner, LiveRecognitionRunsBesideTheFramesBehindIt) {
  const fs::path rec = dir_->path() / "static";
  auto file = io::open_source(rec.string());
  track::Tracker::Lock lock;
  {
    track::Rig rig = track::open_rig(rec.string(), file->size(), std::nullopt, std::nullopt);
    track::Tracker t(*profile_, track::TrackerConfig{}, rig.rectification.Q, file->size());
    FrameWork f;
    ASSERT_TRUE(capture(*file, f));
    front_end(*rig.left, true, f);
    front_end(*rig.right, false, f);
    lock = t.recognize_lock(0, f.left, f.right, t.recognition_hint());
    ASSERT_TRUE(lock.found);
  }
  auto again = io::open_source(rec.string());
  MemorySource frames(*again);
  HeldRecognizer held(lock, 3);
  LoopCamera camera(
      frames, std::chrono::microseconds(1000), [&held] { return held.released(); }, 40);
  const fs::path log_file = dir_->path() / "apart_latency.csv";
  LatencyLogOptions lo;
  lo.run_mode = RunMode::live;
  LatencyLogWriter log(log_file, lo);
  Outputs extra;
  extra.latency = &log;
  extra.on_pose = [&](const FrameWork& w) {
    if (w.record.mode == Mode::pending) held.saw_pending();
  };
  GraphOptions o;
  o.run_mode = RunMode::live;
  o.tokens = 4;
  o.threads = 2;
  o.defer_recognition = true;  // track --recognize-apart
  const Run live = run("static", o, &camera, &extra,
                       [&](track::Tracker& t) { t.set_recognizer(std::make_unique<LentRecognizer>(held)); });
  log.close();
  EXPECT_TRUE(held.held_ok()) << "no frame came out while the recognition ran: they waited behind it";
  EXPECT_TRUE(live.graph.deferred);
  EXPECT_GE(live.graph.recognitions, 1);
  EXPECT_GE(live.graph.pending, 3);
  EXPECT_EQ(live.stats.frames + live.graph.dropped_total(), camera.read())
      << "every frame processed or dropped";

  const profiling::LatencyLog parsed = profiling::read_latency_log(log_file);
  ASSERT_EQ(static_cast<int64_t>(parsed.records.size()), camera.read());
  std::map<int64_t, Mode> mode_of;
  int64_t pending = 0;
  for (const auto& r : parsed.records) {
    if (r.drop == DropReason::none) mode_of[r.frame_id] = r.mode;
    pending += r.mode == Mode::pending;
  }
  EXPECT_EQ(pending, live.graph.pending) << "the log's pending frames are the end report's";
  // In frame order: the first frame recognizes (apart), then pending frames only, then the first
  // located frame, tracked from the lock; no frame located before it.
  ASSERT_FALSE(live.poses.empty());
  EXPECT_EQ(live.poses.front().mode, track::Mode::kRecognize);
  EXPECT_FALSE(live.poses.front().located);
  EXPECT_EQ(mode_of.at(live.poses.front().frame_id), Mode::recognize);
  size_t first = 1;
  while (first < live.poses.size() && !live.poses[first].located) {
    EXPECT_EQ(mode_of.at(live.poses[first].frame_id), Mode::pending)
        << "frame " << live.poses[first].frame_id;
    ++first;
  }
  ASSERT_LT(first, live.poses.size()) << "no frame adopted the lock";
  EXPECT_GE(first, 4u) << "three frames pending at least before the lock was there";
  EXPECT_EQ(live.poses[first].mode, track::Mode::kTrack);
  EXPECT_TRUE(live.poses[first].valid);
  int64_t located = 0;
  for (size_t i = first; i < live.poses.size(); ++i) located += live.poses[i].located;
  EXPECT_GT(located, static_cast<int64_t>(live.poses.size() - first) / 2) << "the static face stays tracked";
  for (size_t i = 1; i < live.poses.size(); ++i)
    EXPECT_LT(live.poses[i - 1].frame_id, live.poses[i].frame_id);

  // The same camera without --recognize-apart's option: nothing pending, the tracker's own recognizer.
  frames.rewind();
  LoopCamera short_camera(
      frames, std::chrono::microseconds(1000), [] { return true; }, 30);
  o.defer_recognition = false;
  const Run in_frame = run("static", o, &short_camera);
  EXPECT_FALSE(in_frame.graph.deferred);
  EXPECT_EQ(in_frame.graph.pending, 0);
  EXPECT_TRUE(in_frame.poses.front().located) << "recognized and located in its own frame";
}

TEST_F(GraphRunner, RejectsBadOptions) {
  const fs::path rec = dir_->path() / "static";
  auto source = io::open_source(rec.string());
  track::Rig rig = track::open_rig(rec.string(), source->size(), std::nullopt, std::nullopt);
  track::Tracker tracker(*profile_, track::TrackerConfig{}, rig.rectification.Q, source->size());
  Outputs out;
  GraphOptions o;
  o.tokens = 0;
  EXPECT_THROW(run_graph(*source, rig, tracker, out, o), std::invalid_argument);
  o.tokens = 2;
  o.threads = -1;
  EXPECT_THROW(run_graph(*source, rig, tracker, out, o), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::engine::flow
