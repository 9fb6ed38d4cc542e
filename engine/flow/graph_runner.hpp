// The flow-graph runner (DESIGN.md, "The graph"): the one place that wires the oneTBB graph.
//
//   capture: admits frames, numbers them 0, 1, 2, ... after the point where drops happen
//     replay: input_node ─► [limiter_node, tokens] ──► every frame in order, nothing dropped
//     live:   a reading thread of its own, outside the arena (it sleeps in the cameras' read, and the
//             arena's threads all stay free for frames), admits a frame only when a slot (token) is
//             free, else drops it at the head (no_token); admitted frames enter at a broadcast_node
//   ├─► left front end  (shading → rectify → pyramid) ─┐  in parallel, any number of frames at once
//   └─► right front end                                ─┤
//                                                       ▼  join_node, key_matching on the admission number
//   sequencer_node (admission order) ─► tracker (serial; RECOGNIZE: the six scans of both sides'
//   levels in parallel; TRACK: the window search's eight parts in parallel, scan/window_search.hpp)
//   ─► sequencer_node ─► output (serial, in order) ─► the slot back to the pool
//   (+ the limiter)
//   live, one track (GraphOptions::defer_recognition): a frame that needs recognition hands it to a
//   thread of its own, outside the arena and below the frames' priority (deferred_recognition.hpp),
//   and goes on at once; the frames behind it go out pending until it ends, the next adopts its lock
//   with region feedback (Outputs::regions, live cameras): output ─► sequencer_node ─► feedback
//   (serial: the pose to the region planner, region_feedback.hpp; then the slot back) ─ ─► the live
//   source applies the regions at its next read (the graph's one edge back to its head)
//
// The messages are pointers to pooled slots: a fixed pool of FrameWork (raw frames, shading scratch,
// pyramids) sized to the tokens, allocated before the run; their images are reused frame after frame,
// so after the first frames of a slot nothing is allocated per frame. The node bodies are those of
// bodies.hpp (the serial runner's), so both runners give the same poses bit for bit.
#pragma once

#include <array>
#include <cstdint>

#include "engine/flow/bodies.hpp"

namespace headtrack::engine::flow {

struct GraphOptions {
  RunMode run_mode = RunMode::replay;
  int tokens = 4;   // frames in flight at most (the slot pool's size); at least 1
  int threads = 0;  // worker threads of the graph's task arena; 0: oneTBB's default (every core)
  // Live: the reading thread (its own, outside the arena) runs SCHED_FIFO at this priority (1-99;
  // 0: normal). A refusal (no privilege) is reported on stderr and the run goes on.
  int capture_priority = 0;
  // The threads that run the graph's nodes (the arena's workers and the caller) run SCHED_FIFO at
  // this priority while they work in it (1-99; 0: normal); refused: reported once, the run goes on.
  int worker_priority = 0;
  // Live, one track: recognition apart from the frames (deferred_recognition.hpp): a frame that needs
  // recognition goes out at once, not located, its recognition runs on a thread of its own beside the
  // frames behind it (which go out pending), and the first frame after it adopts the lock. false: the
  // tracker recognizes inside the frame, as in replay (the frames behind it wait in the graph).
  // Replay never defers. Off by default (`track --recognize-apart`): under ASan, where a recognition
  // takes about 4x longer, test_live_track's 500 fps run with regions of interest lost the face over
  // and over with it (37 recognitions in 599 frames, no region held long enough to move).
  bool defer_recognition = false;
};

struct GraphStats : RunStats {
  // Frames dropped at the head, by reason (index: DropReason). Replay drops none.
  std::array<int64_t, kDropReasonCount> dropped{};
  int64_t dropped_total() const {
    int64_t n = 0;
    for (int64_t d : dropped) n += d;
    return n;
  }
  int slots = 0;                  // FrameWork slots in the pool (allocated once, before the run)
  int64_t slot_acquisitions = 0;  // frames admitted into a slot (= frames, every one reused a slot)
  // Times a slot's pyramid, shading or raw buffers changed address between two of its frames after its
  // first frame: 0 when nothing is allocated per frame after warm-up.
  int64_t buffer_reallocations = 0;
  int threads = 0;  // the arena's concurrency the run used
  // Recognition apart from the frames (live): whether it was on, recognitions started, and frames that
  // went out pending while one ran.
  bool deferred = false;
  int64_t recognitions = 0;
  int64_t pending = 0;
};

// Runs `source` through the graph until its end or max_frames admitted frames. Results and latency
// records go to `outputs` in frame order (dropped frames' records too, with their reason, from the
// capture node). Exceptions thrown by a node (a bad frame) cancel the graph and are rethrown here.
// Throws std::invalid_argument on tokens < 1 or threads < 0.
GraphStats run_graph(io::FrameSource& source, track::Rig& rig, track::Tracker& tracker, Outputs& outputs,
                     const GraphOptions& options = {}, int64_t max_frames = -1);

}  // namespace headtrack::engine::flow
