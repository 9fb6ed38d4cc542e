#include "engine/flow/graph_runner.hpp"

#include "engine/flow/deferred_recognition.hpp"
#include "engine/flow/frame_tap.hpp"

#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <oneapi/tbb/task_scheduler_observer.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "base/realtime.hpp"
#include "engine/core/bounded_queue.hpp"
#include "engine/core/threading.hpp"

namespace headtrack::engine::flow {
namespace {

namespace fg = oneapi::tbb::flow;

// One frame in flight: its whole state plus its admission number (0, 1, 2, ... over admitted frames
// only, so the join and the sequencer never wait for a dropped frame's number).
struct Slot {
  FrameWork w;
  int64_t seq = -1;
  int64_t uses = 0;  // frames this slot carried
  // The addresses of the slot's own buffers after its previous frame (reallocation check).
  std::array<const uint8_t*, 6> buffers{};
};

std::array<const uint8_t*, 6> own_buffers(const FrameWork& w) {
  // Level 0 may be a header over the raw frame (no shading, no rectification) and the raw frames
  // rotate between slots in live mode, so only the buffers the slot always owns are compared.
  return {w.left.level[1].data,  w.left.level[2].data, w.right.level[1].data,
          w.right.level[2].data, w.shaded_left.data,   w.shaded_right.data};
}

using Pair = std::tuple<Slot*, Slot*>;

// The head of the graph: reads frames and admits them into free slots. Called by the input node
// (replay) or the reading thread (live) only, one call at a time.
class Capture {
 public:
  Capture(io::FrameSource& source, const GraphOptions& options, int64_t max_frames, Outputs& outputs,
          BoundedQueue<Slot*>& free_slots, GraphStats& stats)
      : source_(source),
        options_(options),
        max_frames_(max_frames),
        outputs_(outputs),
        free_(free_slots),
        stats_(stats) {}

  // The next admitted slot, or nullptr at the end of the source.
  Slot* next() {
    while (max_frames_ < 0 || read_ < max_frames_) {
      if (options_.run_mode == RunMode::replay) return next_replay();
      Slot* s = next_live();
      if (s != nullptr || done_) return s;
    }
    return nullptr;
  }

 private:
  Slot* admit(Slot* s) {
    s->seq = admitted_++;
    ++s->uses;
    ++stats_.slot_acquisitions;
    return s;
  }

  // Replay: the limiter holds the input node back until a token is free, and the pool has one slot
  // more than the tokens (for the frame the input node holds), so a slot is always free here.
  Slot* next_replay() {
    Slot* s = nullptr;
    if (!free_.try_pop(s)) throw std::logic_error("graph runner: no free slot in replay (a wiring bug)");
    if (!capture(source_, s->w)) {
      free_.try_push(s);
      return nullptr;
    }
    if (outputs_.tap != nullptr) outputs_.tap->on_read(s->w);
    ++read_;
    return admit(s);
  }

  // Live: the frame is read first (the camera delivers when it does), then admitted only if a slot is
  // free now; else it is dropped here, at the head, and its record says why.
  Slot* next_live() {
    if (!capture(source_, incoming_)) {
      done_ = true;
      return nullptr;
    }
    if (outputs_.tap != nullptr) outputs_.tap->on_read(incoming_);
    ++read_;
    Slot* s = nullptr;
    if (!free_.try_pop(s)) {
      incoming_.record.drop = DropReason::no_token;
      ++stats_.dropped[static_cast<std::size_t>(DropReason::no_token)];
      if (outputs_.latency != nullptr) outputs_.latency->submit(incoming_.record);
      if (outputs_.tap != nullptr) outputs_.tap->on_drop(DropReason::no_token);
      return nullptr;
    }
    // Swap the image buffers (headers only: every raw buffer has the source's size, none is allocated).
    std::swap(s->w.raw_left, incoming_.raw_left);
    std::swap(s->w.raw_right, incoming_.raw_right);
    s->w.info = incoming_.info;
    s->w.record = incoming_.record;
    return admit(s);
  }

  io::FrameSource& source_;
  const GraphOptions& options_;
  int64_t max_frames_;
  Outputs& outputs_;
  BoundedQueue<Slot*>& free_;
  GraphStats& stats_;
  FrameWork incoming_;  // live: where a frame lands before it is admitted or dropped
  int64_t read_ = 0;
  int64_t admitted_ = 0;
  bool done_ = false;
};

// A node body that records the first exception of the run before it cancels the graph, so the live
// reader (outside the graph) stops too.
template <class F>
auto guarded(std::atomic<bool>& failed, F f) {
  return [&failed, f](auto&&... args) {
    try {
      return f(std::forward<decltype(args)>(args)...);
    } catch (...) {
      failed.store(true);
      throw;
    }
  };
}

// Every thread that works in the arena (its workers and the caller) runs SCHED_FIFO at `priority`
// while it is there, and the normal policy again when it leaves.
class RealtimeWorkers : public oneapi::tbb::task_scheduler_observer {
 public:
  RealtimeWorkers(oneapi::tbb::task_arena& arena, int priority)
      : task_scheduler_observer(arena), priority_(priority) {
    observe(true);
  }
  ~RealtimeWorkers() override { observe(false); }
  RealtimeWorkers(const RealtimeWorkers&) = delete;
  RealtimeWorkers& operator=(const RealtimeWorkers&) = delete;

  void on_scheduler_entry(bool) override {
    if (!base::make_realtime(priority_) && !reported_.exchange(true))
      std::fprintf(stderr,
                   "graph runner: SCHED_FIFO priority %d refused for the worker threads (needs root)\n",
                   priority_);
  }
  void on_scheduler_exit(bool) override { base::make_normal(); }

 private:
  int priority_;
  std::atomic<bool> reported_{false};
};

// Live, recognition apart from the frames (deferred_recognition.hpp): its own thread, outside the arena
// (both arena threads stay free for frames), below the frames' priority, so a frame that needs a core
// takes it from the recognition rather than wait for it. With SCHED_FIFO workers at P (track
// --realtime): SCHED_FIFO at P - 1, under every thread that carries frames, over the machine's normal
// programs (measured: as a normal thread it took 2-3 frame periods a recognition under the shared
// machine's load, and 5-7 % of the frames went out pending instead of 0.2 %, for no better p99;
// bench/RESULTS.md, "Recognition beside the frames"); the normal policy when P is 1. With normal
// workers: the normal policy at nice + kRecognitionNice, so that the frames' threads win the cores
// from it. One recognition at a time.
class RecognitionThread {
 public:
  static constexpr int kRecognitionNice = 5;

  RecognitionThread(DeferredRecognition& deferred, int worker_priority, std::atomic<bool>& failed)
      : deferred_(deferred),
        realtime_workers_(worker_priority > 0),
        priority_(worker_priority > 1 ? worker_priority - 1 : 0),
        failed_(failed),
        thread_([this] { loop(); }) {}
  ~RecognitionThread() { join(); }  // on an error of the graph's own: that one is what the run throws
  RecognitionThread(const RecognitionThread&) = delete;
  RecognitionThread& operator=(const RecognitionThread&) = delete;

  // The recognition DeferredRecognition::track asked for (the tracker node; never while one runs).
  void start() {
    const std::lock_guard lock(mutex_);
    job_ = true;
    changed_.notify_one();
  }
  // After the graph: the recognition running ends, then the thread; its error, if any, is rethrown.
  void finish() {
    join();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void join() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
      changed_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
  }
  void loop() {
    // The creating thread may be SCHED_FIFO (a worker): this one is always set.
    if (priority_ == 0 || !base::make_realtime(priority_)) base::make_normal();
    if (!realtime_workers_) {
      errno = 0;
      const int nice = getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
      if (errno == 0) setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice + kRecognitionNice);
    }
    std::unique_lock lock(mutex_);
    for (;;) {
      changed_.wait(lock, [&] { return job_ || stop_; });
      if (!job_) return;
      job_ = false;
      lock.unlock();
      try {
        deferred_.run();
      } catch (...) {
        error_ = std::current_exception();
        failed_.store(true);  // the reader stops; the graph drains
      }
      lock.lock();
      if (error_) return;
    }
  }

  DeferredRecognition& deferred_;
  bool realtime_workers_;  // the workers run SCHED_FIFO
  int priority_;           // this thread's SCHED_FIFO priority, 0: the normal policy
  std::atomic<bool>& failed_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool job_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the rest is there
};

}  // namespace

// The tracker's plans for the frames after the one it finished (Tracker::plan), for the front ends of
// frames already in flight: the tracker's state is its own thread's, so plans are made on it, after
// each frame, for the next two frames, and read under a lock by the front ends (a frame further on
// takes the second; what a plan misses the tracker requires itself, so poses never depend on it).
class PlanBox {
 public:
  void publish(const track::Tracker& tracker, int64_t frame_id) {
    auto next = tracker.plan(frame_id + 1);
    auto after = tracker.plan(frame_id + 2);
    const std::lock_guard lock(mutex_);
    last_ = frame_id;
    next_ = next;
    after_ = after;
  }
  std::optional<track::Tracker::FramePlan> get(int64_t frame_id) const {
    const std::lock_guard lock(mutex_);
    if (last_ < 0 || frame_id <= last_) return std::nullopt;
    return frame_id == last_ + 1 ? next_ : after_;
  }

 private:
  mutable std::mutex mutex_;
  int64_t last_ = -1;
  std::optional<track::Tracker::FramePlan> next_, after_;
};

GraphStats run_graph(io::FrameSource& source, track::Rig& rig, track::Tracker& tracker, Outputs& outputs,
                     const GraphOptions& options, int64_t max_frames) {
  use_engine_threads_only();
  if (options.tokens < 1) throw std::invalid_argument("graph runner: tokens must be at least 1");
  if (options.threads < 0) throw std::invalid_argument("graph runner: threads must be 0 (default) or more");
  const bool replay = options.run_mode == RunMode::replay;

  GraphStats stats;
  // All slots up front; the free list is the token pool.
  stats.slots = options.tokens + (replay ? 1 : 0);
  std::vector<std::unique_ptr<Slot>> slots;
  BoundedQueue<Slot*> free_slots(static_cast<std::size_t>(stats.slots));
  for (int i = 0; i < stats.slots; ++i) {
    slots.push_back(std::make_unique<Slot>());
    free_slots.try_push(slots.back().get());
  }

  Capture capture_head(source, options, max_frames, outputs, free_slots, stats);
  track::CameraFrontEnd& fe_left = *rig.left;
  track::CameraFrontEnd& fe_right = *rig.right;

  oneapi::tbb::task_arena arena(options.threads > 0 ? options.threads
                                                    : oneapi::tbb::info::default_concurrency());
  stats.threads = arena.max_concurrency();
  // A recognition frame's six scans (two sides, three levels) and a tracking frame's search parts on
  // the arena's threads; the tracker combines them in a fixed order, so the poses are the serial
  // runner's. Isolated: while a thread waits for its parts it runs no other frame's work, which would
  // hold this frame up. Restored on every way out.
  tracker.set_task_runner([](int n, const std::function<void(int)>& task) {
    oneapi::tbb::this_task_arena::isolate([&] {
      oneapi::tbb::parallel_for(
          0, n, [&](int i) { task(i); }, oneapi::tbb::simple_partitioner());
    });
  });
  struct RestoreRunner {
    track::Tracker& t;
    ~RestoreRunner() { t.set_task_runner({}); }
  } restore{tracker};
  std::optional<RealtimeWorkers> realtime;
  if (options.worker_priority > 0) realtime.emplace(arena, options.worker_priority);
  std::atomic<bool> failed{false};
  PlanBox plans;
  // Live, one track: recognition on a thread of its own beside the frames (the tracker's deferral is
  // turned off again when this goes, after the graph).
  std::optional<DeferredRecognition> deferred;
  std::optional<RecognitionThread> recognition;
  if (!replay && options.defer_recognition && tracker.max_users() == 1) {
    deferred.emplace(tracker);
    recognition.emplace(*deferred, options.worker_priority, failed);
  }
  const auto start = std::chrono::steady_clock::now();
  arena.execute([&] {
    fg::graph g;

    // Replay: the input node reads a frame whenever the limiter lets one in. Live: a thread of its own
    // (below) reads, outside the arena: it sleeps until the cameras deliver, and every arena thread
    // stays free for the frames; an admitted frame enters through live_head.
    fg::input_node<Slot*> capture_node(g, [&](oneapi::tbb::flow_control& fc) -> Slot* {
      Slot* s = capture_head.next();
      if (s == nullptr) fc.stop();
      return s;
    });
    fg::broadcast_node<Slot*> live_head(g);
    fg::limiter_node<Slot*> tokens(g, static_cast<std::size_t>(options.tokens));

    // Any number of frames' front ends at once: shade/rectify/reduce are const and write the slot's
    // buffers only.
    // While tracking, each only over the tracker's plan for its frame (window-only front end).
    fg::function_node<Slot*, Slot*> left_node(g, fg::unlimited, guarded(failed, [&](Slot* s) {
                                                const auto plan = plans.get(s->w.info.frame_id);
                                                front_end(fe_left, true, s->w, plan ? &plan->left : nullptr);
                                                return s;
                                              }));
    fg::function_node<Slot*, Slot*> right_node(g, fg::unlimited, guarded(failed, [&](Slot* s) {
                                                 const auto plan = plans.get(s->w.info.frame_id);
                                                 front_end(fe_right, false, s->w,
                                                           plan ? &plan->right : nullptr);
                                                 return s;
                                               }));

    // Both halves of one frame, matched by admission number (never by arrival order).
    auto key = [](Slot* const& s) { return s->seq; };
    fg::join_node<Pair, fg::key_matching<int64_t>> join(g, key, key);
    // The tracker is the graph's one loop: frames reach it in admission order.
    fg::sequencer_node<Pair> in_order(
        g, [](const Pair& p) { return static_cast<std::size_t>(std::get<0>(p)->seq); });
    fg::function_node<Pair, Slot*> tracker_node(g, fg::serial, guarded(failed, [&](const Pair& p) {
                                                  Slot* s = std::get<0>(p);
                                                  if (!deferred)
                                                    track_frame(tracker, s->w);
                                                  else if (deferred->track(s->w))
                                                    recognition->start();
                                                  plans.publish(tracker, s->w.info.frame_id);
                                                  return s;
                                                }));
    // A serial node's successors are not fed in its processing order: when a body ends, oneTBB spawns
    // the next queued input's task before it puts the result to the successors, so another thread can
    // finish frame n+1's tracker body and reach the output first (seen: a poses file with frame 11
    // after 13). The tracker's state stays right (its bodies run one at a time, in order); the
    // outputs are put back in admission order here.
    fg::sequencer_node<Slot*> out_order(g, [](Slot* const& s) { return static_cast<std::size_t>(s->seq); });
    // The end of a frame: the slot goes back to the pool before the token, so the capture node always
    // finds a free slot (replay).
    auto release = [&](Slot* s) {
      ++stats.frames;
      const auto now = own_buffers(s->w);
      if (s->uses > 1 && now != s->buffers) ++stats.buffer_reallocations;
      s->buffers = now;
      free_slots.try_push(s);
      return fg::continue_msg();
    };
    // Serial and fed in order. Without region feedback the frame ends here.
    const bool feedback = outputs.regions != nullptr;
    using OutputNode = fg::multifunction_node<Slot*, std::tuple<fg::continue_msg, Slot*>>;
    OutputNode output_node(g, fg::serial, guarded(failed, [&](Slot* s, OutputNode::output_ports_type& ports) {
                             output(outputs, s->w);
                             if (feedback)
                               std::get<1>(ports).try_put(s);
                             else
                               std::get<0>(ports).try_put(release(s));
                           }));
    // The feedback edge (region_feedback.hpp): each frame's pose to the region planner, in frame order
    // (a sequencer again: the serial output node's successors are not fed in its order), then the frame
    // ends; the regions reach the live source at its next read.
    fg::sequencer_node<Slot*> feedback_order(g,
                                             [](Slot* const& s) { return static_cast<std::size_t>(s->seq); });
    fg::function_node<Slot*, fg::continue_msg> feedback_node(g, fg::serial, guarded(failed, [&](Slot* s) {
                                                               feed_back(outputs, s->w);
                                                               return release(s);
                                                             }));

    if (replay) {
      fg::make_edge(capture_node, tokens);
      fg::make_edge(tokens, left_node);
      fg::make_edge(tokens, right_node);
    } else {
      fg::make_edge(live_head, left_node);
      fg::make_edge(live_head, right_node);
    }
    fg::make_edge(left_node, fg::input_port<0>(join));
    fg::make_edge(right_node, fg::input_port<1>(join));
    fg::make_edge(join, in_order);
    fg::make_edge(in_order, tracker_node);
    fg::make_edge(tracker_node, out_order);
    fg::make_edge(out_order, output_node);
    if (feedback) {
      fg::make_edge(fg::output_port<1>(output_node), feedback_order);
      fg::make_edge(feedback_order, feedback_node);
      if (replay) fg::make_edge(feedback_node, tokens.decrementer());
    } else if (replay) {
      fg::make_edge(fg::output_port<0>(output_node), tokens.decrementer());
    }

    if (replay) {
      capture_node.activate();
      g.wait_for_all();
      return;
    }
    // The reader holds the graph open (reserve_wait) until the source ends, max_frames, or a node
    // failed; wait_for_all then returns once the frames in flight are out.
    std::exception_ptr reader_error;
    g.reserve_wait();
    std::thread reader([&] {
      if (options.capture_priority > 0 && !base::make_realtime(options.capture_priority))
        std::fprintf(stderr,
                     "graph runner: SCHED_FIFO priority %d refused for the reading thread (needs root)\n",
                     options.capture_priority);
      try {
        while (!failed.load()) {
          Slot* s = capture_head.next();
          if (s == nullptr) break;
          live_head.try_put(s);  // the front ends' tasks go to the graph's arena
        }
      } catch (...) {
        reader_error = std::current_exception();
      }
      g.release_wait();
    });
    try {
      g.wait_for_all();
    } catch (...) {
      reader.join();
      throw;
    }
    reader.join();
    if (reader_error) std::rethrow_exception(reader_error);
    if (recognition) recognition->finish();  // its error, after the frames in flight are out
  });
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (outputs.latency != nullptr) stats.latency_lost = outputs.latency->lost();
  if (deferred) {
    stats.deferred = true;
    stats.recognitions = deferred->started();
    stats.pending = deferred->pending();
  }
  return stats;
}

}  // namespace headtrack::engine::flow
