// The latency log: every frame's LatencyRecord, written by a background thread from a lock-free ring.
//
// File format (CSV, version 2; profiling/latency_log.hpp reads it, and version 1):
//   # headtrack latency log v2
//   # run_mode=replay|live
//   # camera_clock=host|camera     host: camera_ns is on the host steady clock, comparable with the
//                                  other columns; camera: the camera's own clock, only differences count
//   # source=TEXT                  optional, what was run (one line)
//   frame_id,camera_ns,arrival_ns,capture_start_ns,capture_end_ns,shading_l_start_ns,...,output_ns,mode,drop
//   0,1000,2000,2100,2300,...,9000,track,
//   ...
//   # end records=N lost=M
// One row per frame, in the order the records were submitted (not necessarily frame id order). The stage
// columns follow the Stage list (latency_record.hpp), two per stage. Times are integers in ns; an empty
// field is a time never stamped. mode is none|recognize|track; drop is empty for a frame that went
// through, else pool_empty|no_token|capture_error. The end line says how many rows the file holds and
// how many records the writer lost because the ring was full (the writer fell behind); a file without
// it is incomplete.
// Versions: 2 added the stage `wait` (live: the reading thread waiting for the next pair) and moved a live
// frame's capture start and arrival_ns to the pair's arrival on the host; in version 1 a live frame's
// capture ran from the start of read() and so held the wait (about one frame period).
//
// Crash safety: the log is written under a temporary name beside FILE (".FILE.tmp.PID.RANDOM",
// io::OutputFile) and renamed to FILE by close(); an existing FILE is replaced only then, whole. A FIFO
// or a character device (/dev/null) is written in place; a folder or another device is refused. A
// writer destroyed without close() (an exception unwound the run) removes its temporary file.
//
// Threads: submit() may be called from any number of threads at once (the ring is a multi-producer
// queue); it copies the record into a preallocated cell and returns: no lock, no allocation, no system
// call. One background thread drains the ring every drain_interval and writes the rows.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "engine/core/bounded_queue.hpp"
#include "engine/core/latency_record.hpp"

namespace headtrack::io {
class OutputFile;
}

namespace headtrack::engine {

inline constexpr int kLatencyLogVersion = 2;
inline constexpr std::string_view kLatencyLogMagic = "# headtrack latency log v2";
inline constexpr std::string_view kLatencyLogMagicPrefix = "# headtrack latency log v";

std::string_view run_mode_name(RunMode m) noexcept;  // "replay", "live"

// The CSV header row (no newline): frame_id,camera_ns,arrival_ns,<stage>_start_ns,<stage>_end_ns,...
std::string latency_log_columns();

struct LatencyLogOptions {
  std::size_t ring_capacity = 8192;  // records; rounded up to a power of two. 8192 is 4 s at 2000 fps.
  std::chrono::milliseconds drain_interval{5};
  RunMode run_mode = RunMode::replay;
  bool camera_clock_is_host = false;
  // Added to camera_ns as rows are written (off the hot path): moves camera timestamps taken on another
  // host clock onto the steady clock (e.g. cameras stamping CLOCK_REALTIME, see host_realtime_offset_ns).
  int64_t camera_offset_ns = 0;
  std::string source;  // newlines are replaced by spaces
};

// steady clock - CLOCK_REALTIME now: add it to a CLOCK_REALTIME time to get the steady clock's (exact
// to the clock read's jitter, a microsecond; unless the wall clock is stepped during the run).
int64_t host_realtime_offset_ns();

class LatencyLogWriter {
 public:
  // Creates the temporary file and starts the writer thread. Throws std::runtime_error naming the file if
  // it cannot be created.
  explicit LatencyLogWriter(std::filesystem::path path, LatencyLogOptions options = {});
  ~LatencyLogWriter();
  LatencyLogWriter(const LatencyLogWriter&) = delete;
  LatencyLogWriter& operator=(const LatencyLogWriter&) = delete;

  // Hot path, any thread. False when the ring was full: the record is lost and counted.
  bool submit(const LatencyRecord& record) noexcept {
    if (ring_.try_push(record)) {
      return true;
    }
    lost_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  struct Stats {
    uint64_t written = 0;  // rows in the file
    uint64_t lost = 0;     // records dropped because the ring was full
  };
  // Stops the writer after it has drained everything submitted before this call, writes the end line and
  // renames the file into place. Throws std::runtime_error naming the file on a write error (the
  // temporary file is then removed). Call once, after the producers have stopped.
  Stats close();

  uint64_t lost() const noexcept { return lost_.load(std::memory_order_relaxed); }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  void run();
  void drain();
  void stop_thread();

  std::filesystem::path path_;
  std::unique_ptr<io::OutputFile> out_;
  LatencyLogOptions options_;
  BoundedQueue<LatencyRecord> ring_;
  std::atomic<uint64_t> lost_{0};

  // Only the writer thread touches these while it runs; close() reads them after joining it.
  std::FILE* file_ = nullptr;
  uint64_t written_ = 0;
  bool write_failed_ = false;
  std::string row_buffer_;

  std::mutex mutex_;  // guards stop_ only; never taken on the hot path
  std::condition_variable wake_;
  bool stop_ = false;
  bool closed_ = false;
  std::thread thread_;
};

}  // namespace headtrack::engine
