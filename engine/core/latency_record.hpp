// The per-frame latency record (DESIGN.md, "The graph"): what happened to one frame and when, on the
// host's steady clock in nanoseconds. Node adapters stamp it; stage code never sees it.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "base/vocabulary.hpp"

namespace headtrack::engine {

// The host clock every stamp is taken on (CLOCK_MONOTONIC on Linux), in nanoseconds.
inline int64_t steady_now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// A time that was never stamped (the frame never reached that point, or was dropped before it).
inline constexpr int64_t kNoTime = std::numeric_limits<int64_t>::min();

// The pipeline stages, in pipeline order. To add a stage, add one X(name) line here: the enum, the names,
// the log columns and the report pick it up. The names are the latency log's column stems, so renaming
// one makes older logs unreadable by name (the reader then reports the unknown column); a log without a
// stage's columns (an older one) reads as that stage never stamped.
//   wait     live sources: the reading thread waiting for the next pair, from the start of read() to the
//            pair's arrival on this host (about the frame period when it keeps up): idle time, not
//            latency; never stamped for files
//   capture  from the pair's arrival (live: its later half's first packet; files: the start of read())
//            to the pair handed to the graph
#define HEADTRACK_ENGINE_STAGES(X) \
  X(wait)                          \
  X(capture)                       \
  X(shading_l)                     \
  X(shading_r)                     \
  X(rectify_l)                     \
  X(rectify_r)                     \
  X(pyramid_l)                     \
  X(pyramid_r)                     \
  X(tracker)                       \
  X(output)

enum class Stage : uint8_t {
#define HEADTRACK_ENGINE_STAGE_ENUM(name) name,
  HEADTRACK_ENGINE_STAGES(HEADTRACK_ENGINE_STAGE_ENUM)
#undef HEADTRACK_ENGINE_STAGE_ENUM
};

// Every stage, in pipeline order, for loops over stages.
inline constexpr Stage kStages[] = {
#define HEADTRACK_ENGINE_STAGE_VALUE(name) Stage::name,
    HEADTRACK_ENGINE_STAGES(HEADTRACK_ENGINE_STAGE_VALUE)
#undef HEADTRACK_ENGINE_STAGE_VALUE
};
inline constexpr std::size_t kStageCount = std::size(kStages);

// "capture", "shading_l", ...
std::string_view stage_name(Stage s) noexcept;
std::optional<Stage> parse_stage(std::string_view name) noexcept;
inline constexpr std::size_t index_of(Stage s) noexcept {
  return static_cast<std::size_t>(s);
}
inline constexpr Stage stage_at(std::size_t i) noexcept {
  return static_cast<Stage>(i);
}

// The tracker's mode when it finished the frame; none for a frame that never reached the tracker;
// pending: a live frame that went out not located while the recognition of an earlier frame ran beside
// it (recognition apart from the frames, engine/flow/deferred_recognition.hpp).
enum class Mode : uint8_t { none = 0, recognize = 1, track = 2, pending = 3 };
constexpr Mode log_mode(headtrack::Mode m) {
  return m == headtrack::Mode::kTrack ? Mode::track : Mode::recognize;
}
inline constexpr std::size_t kModeCount = 4;
std::string_view mode_name(Mode m) noexcept;  // "none", "recognize", "track", "pending"
std::optional<Mode> parse_mode(std::string_view name) noexcept;

// Why a frame was dropped (none: it went through).
enum class DropReason : uint8_t {
  none = 0,
  pool_empty = 1,    // live: no free frame buffer when the camera delivered it
  no_token = 2,      // live: the graph was full (no free token at the head)
  capture_error = 3  // a side was missing or unreadable
};
inline constexpr std::size_t kDropReasonCount = 4;
std::string_view drop_reason_name(DropReason r) noexcept;  // "", "pool_empty", "no_token", "capture_error"
std::optional<DropReason> parse_drop_reason(std::string_view name) noexcept;

// Replay admits every frame in order; live drops at the head.
enum class RunMode : uint8_t { replay = 0, live = 1 };

// Trivially copyable, fixed size: it is copied into the ring by value, never allocates.
struct LatencyRecord {
  int64_t frame_id = -1;
  int64_t camera_ns = kNoTime;   // the camera's timestamp of the frame (left), on the camera's clock
  int64_t arrival_ns = kNoTime;  // when the host had the frame (steady clock; live: the pair's arrival)
  std::array<int64_t, kStageCount> start_ns{};
  std::array<int64_t, kStageCount> end_ns{};
  int64_t output_ns = kNoTime;  // when the pose left the process (steady clock)
  Mode mode = Mode::none;
  DropReason drop = DropReason::none;

  LatencyRecord() { clear(); }
  // Back to "nothing stamped", for reuse of a pooled frame.
  void clear() noexcept {
    frame_id = -1;
    camera_ns = kNoTime;
    arrival_ns = kNoTime;
    start_ns.fill(kNoTime);
    end_ns.fill(kNoTime);
    output_ns = kNoTime;
    mode = Mode::none;
    drop = DropReason::none;
  }

  void stamp_start(Stage s, int64_t t = steady_now_ns()) noexcept { start_ns[index_of(s)] = t; }
  void stamp_end(Stage s, int64_t t = steady_now_ns()) noexcept { end_ns[index_of(s)] = t; }
  bool has_stage(Stage s) const noexcept {
    return start_ns[index_of(s)] != kNoTime && end_ns[index_of(s)] != kNoTime;
  }
  // end - start, or nullopt where the stage was not stamped on both sides.
  std::optional<int64_t> stage_ns(Stage s) const noexcept {
    if (!has_stage(s)) {
      return std::nullopt;
    }
    return end_ns[index_of(s)] - start_ns[index_of(s)];
  }
};

// Stamps the start of a stage on construction and its end on destruction; for node adapters:
//   { ScopedStage t(frame->record, Stage::shading_l); shading.process(...); }
// Two adapters may stamp different stages of one record from two threads at once (left and right run in
// parallel): they write different members, so there is no race; the join that follows orders them.
class ScopedStage {
 public:
  ScopedStage(LatencyRecord& r, Stage s) noexcept : record_(r), stage_(s) { record_.stamp_start(stage_); }
  ~ScopedStage() { record_.stamp_end(stage_); }
  ScopedStage(const ScopedStage&) = delete;
  ScopedStage& operator=(const ScopedStage&) = delete;

 private:
  LatencyRecord& record_;
  Stage stage_;
};

}  // namespace headtrack::engine
