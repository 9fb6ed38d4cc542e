// The flow graph against the serial runner: the same poses bit for bit on several simulated
// recordings, whatever the number of threads and frames in flight; live mode's drops at the head are
// counted with their reason and every frame is either processed or counted; slots are reused (no
// allocation per frame after warm-up). Runs under TSan in CI (label threads).
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <condition_variable>
#include <fstream>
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
  static Run run(const std::string& recording, const std::optional<GraphOptions>& graph,
                 io::FrameSource* source_override = nullptr, Outputs* extra = nullptr) {
    const fs::path rec = dir_->path() / recording;
    auto file_source = io::open_source(rec.string());
    io::FrameSource& source = source_override != nullptr ? *source_override : *file_source;
    track::Rig rig = track::open_rig(rec.string(), source.size(), std::nullopt, std::nullopt);
    track::Tracker tracker(*profile_, track::TrackerConfig{}, rig.rectification.Q, source.size());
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
