#include "engine/core/latency_log.hpp"

#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace headtrack::engine {
namespace {

void append_time(std::string& buf, int64_t t) {
  buf.push_back(',');
  if (t != kNoTime) {
    fmt::format_to(std::back_inserter(buf), "{}", t);
  }
}

void append_row(std::string& buf, const LatencyRecord& r) {
  fmt::format_to(std::back_inserter(buf), "{}", r.frame_id);
  append_time(buf, r.camera_ns);
  append_time(buf, r.arrival_ns);
  for (std::size_t i = 0; i < kStageCount; ++i) {
    append_time(buf, r.start_ns[i]);
    append_time(buf, r.end_ns[i]);
  }
  append_time(buf, r.output_ns);
  buf.push_back(',');
  const auto mode = mode_name(r.mode);
  buf.append(mode);
  buf.push_back(',');
  const auto drop = drop_reason_name(r.drop);
  buf.append(drop);
  buf.push_back('\n');
}

}  // namespace

std::string_view run_mode_name(RunMode m) noexcept {
  return m == RunMode::live ? "live" : "replay";
}

int64_t host_realtime_offset_ns() {
  // The smallest of a few bracketed reads: the one least disturbed by a preemption.
  int64_t best_gap = INT64_MAX, offset = 0;
  for (int i = 0; i < 5; ++i) {
    const int64_t a = steady_now_ns();
    const int64_t wall = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
    const int64_t b = steady_now_ns();
    if (b - a < best_gap) {
      best_gap = b - a;
      offset = a + (b - a) / 2 - wall;
    }
  }
  return offset;
}

std::string latency_log_columns() {
  std::string s = "frame_id,camera_ns,arrival_ns";
  for (std::size_t i = 0; i < kStageCount; ++i) {
    const auto name = stage_name(stage_at(i));
    s += fmt::format(",{}_start_ns,{}_end_ns", name, name);
  }
  s += ",output_ns,mode,drop";
  return s;
}

LatencyLogWriter::LatencyLogWriter(std::filesystem::path path, LatencyLogOptions options)
    : path_(std::move(path)), options_(std::move(options)), ring_(options_.ring_capacity) {
  if (path_.filename().empty()) {
    throw std::runtime_error("latency log " + path_.string() + ": not a file name");
  }
  // A temporary file beside FILE renamed over it by close(); a FIFO or /dev/null is written in place;
  // a folder or a device is refused (io/atomic_file.hpp).
  out_ = std::make_unique<io::OutputFile>(path_, "latency log");
  file_ = out_->stream();
  std::string source = options_.source;
  std::replace(source.begin(), source.end(), '\n', ' ');
  std::replace(source.begin(), source.end(), '\r', ' ');
  const std::string head =
      fmt::format("{}\n# run_mode={}\n# camera_clock={}\n{}{}\n", kLatencyLogMagic,
                  run_mode_name(options_.run_mode), options_.camera_clock_is_host ? "host" : "camera",
                  source.empty() ? "" : "# source=" + source + "\n", latency_log_columns());
  if (std::fwrite(head.data(), 1, head.size(), file_) != head.size()) {
    write_failed_ = true;
  }
  thread_ = std::thread([this] { run(); });
}

LatencyLogWriter::~LatencyLogWriter() {
  if (closed_) {
    return;
  }
  stop_thread();
  out_.reset();  // the temporary file goes with it
}

void LatencyLogWriter::run() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, options_.drain_interval, [this] { return stop_; });
    lock.unlock();
    drain();
    lock.lock();
  }
}

void LatencyLogWriter::drain() {
  // Rows are formatted into one buffer that keeps its capacity, so a steady run stops allocating after
  // the first drains.
  std::string& buf = row_buffer_;
  buf.clear();
  LatencyRecord r;
  while (ring_.try_pop(r)) {
    if (options_.camera_offset_ns != 0 && r.camera_ns != kNoTime) r.camera_ns += options_.camera_offset_ns;
    append_row(buf, r);
    ++written_;
    if (buf.size() > (1u << 16)) {
      if (std::fwrite(buf.data(), 1, buf.size(), file_) != buf.size()) {
        write_failed_ = true;
      }
      buf.clear();
    }
  }
  if (buf.size() > 0 && std::fwrite(buf.data(), 1, buf.size(), file_) != buf.size()) {
    write_failed_ = true;
  }
  buf.clear();
}

void LatencyLogWriter::stop_thread() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) {
    thread_.join();
  }
}

LatencyLogWriter::Stats LatencyLogWriter::close() {
  if (closed_) {
    throw std::logic_error("latency log " + path_.string() + ": closed twice");
  }
  stop_thread();
  drain();  // anything submitted after the thread's last drain
  Stats stats{written_, lost_.load(std::memory_order_relaxed)};
  const std::string end = fmt::format("# end records={} lost={}\n", stats.written, stats.lost);
  if (std::fwrite(end.data(), 1, end.size(), file_) != end.size()) {
    write_failed_ = true;
  }
  closed_ = true;
  if (write_failed_) {
    const int saved_errno = errno;
    out_.reset();
    file_ = nullptr;
    throw std::runtime_error("latency log " + path_.string() +
                             ": write failed: " + std::strerror(saved_errno));
  }
  try {
    out_->commit();
  } catch (const std::exception& e) {
    out_.reset();
    file_ = nullptr;
    throw std::runtime_error(e.what());
  }
  out_.reset();
  file_ = nullptr;
  return stats;
}

}  // namespace headtrack::engine
