// A synthetic latency log with known numbers, written through the engine's own writer.
#pragma once

#include <filesystem>
#include <vector>

#include "engine/core/latency_log.hpp"

namespace headtrack::test {

// The stages a frame goes through after its arrival: every stage but the wait for it (kTimedStages[k]
// is the k-th row of a report's stages).
inline constexpr std::size_t kTimedStageCount = engine::kStageCount - 1;
inline engine::Stage timed_stage(std::size_t k) {
  return engine::stage_at(k + 1);  // stage 0 is the wait
}

// Frame i (0..n-1): arrival at 1 ms * i; each timed stage k lasts (k + 1) * 1000 + (i % 7) * 10 ns, one
// after the other from arrival; the pose leaves 500 ns after the last stage. With `wait_ns` > 0 the
// reading thread waited that long for the frame (stage wait, ending at its arrival). Every 10th frame
// from 5 on is dropped (no_token, or pool_empty for every 30th) and carries only its arrival time.
// Frames before 20 are in recognize mode, the rest in track. Records are submitted in a
// shuffled-looking order (pairs swapped), as a graph might finish them.
inline std::vector<engine::LatencyRecord> synthetic_records(int n, int64_t camera_offset_ns = -250,
                                                            int64_t wait_ns = 0) {
  namespace e = headtrack::engine;
  static_assert(e::stage_at(0) == e::Stage::wait);
  std::vector<e::LatencyRecord> out;
  for (int i = 0; i < n; ++i) {
    e::LatencyRecord r;
    r.frame_id = i;
    r.arrival_ns = 1'000'000LL * i + 1'000'000'000LL;
    r.camera_ns = r.arrival_ns + camera_offset_ns;
    if (i % 10 == 5) {
      r.drop = i % 30 == 5 ? e::DropReason::pool_empty : e::DropReason::no_token;
      out.push_back(r);
      continue;
    }
    if (wait_ns > 0) {
      r.start_ns[e::index_of(e::Stage::wait)] = r.arrival_ns - wait_ns;
      r.end_ns[e::index_of(e::Stage::wait)] = r.arrival_ns;
    }
    int64_t t = r.arrival_ns;
    for (std::size_t k = 0; k < kTimedStageCount; ++k) {
      const std::size_t s = e::index_of(timed_stage(k));
      r.start_ns[s] = t;
      t += static_cast<int64_t>(k + 1) * 1000 + (i % 7) * 10;
      r.end_ns[s] = t;
    }
    r.output_ns = t + 500;
    r.mode = i < 20 ? e::Mode::recognize : e::Mode::track;
    out.push_back(r);
  }
  for (std::size_t k = 0; k + 1 < out.size(); k += 2) std::swap(out[k], out[k + 1]);
  return out;
}

inline void write_log(const std::filesystem::path& file, const std::vector<engine::LatencyRecord>& records,
                      bool camera_clock_is_host = true) {
  engine::LatencyLogOptions opts;
  opts.run_mode = engine::RunMode::live;
  opts.camera_clock_is_host = camera_clock_is_host;
  opts.source = "synthetic test log";
  opts.ring_capacity = records.size() + 1;
  opts.drain_interval = std::chrono::hours(1);
  engine::LatencyLogWriter w(file, opts);
  for (const auto& r : records) w.submit(r);
  w.close();
}

}  // namespace headtrack::test
