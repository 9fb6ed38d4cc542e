// Reads the latency log that engine::LatencyLogWriter writes (format: engine/core/latency_log.hpp),
// versions 1 and 2.
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/latency_log.hpp"
#include "engine/core/latency_record.hpp"

namespace headtrack::profiling {

// A missing, unreadable, incomplete or malformed log. The message starts with the file name (and the line
// number where one applies) and says what is wrong.
class LatencyLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LatencyLog {
  std::string name;                          // the file it was read from
  int version = engine::kLatencyLogVersion;  // 1: a live frame's capture holds the wait for it
  engine::RunMode run_mode = engine::RunMode::replay;
  bool camera_clock_is_host = false;
  std::string source;
  std::vector<engine::LatencyRecord> records;  // in file order
  uint64_t lost = 0;                           // records the writer lost (ring full)
};

LatencyLog read_latency_log(const std::filesystem::path& path);
// `name` is used in error messages.
LatencyLog parse_latency_log(std::istream& in, const std::string& name);

}  // namespace headtrack::profiling
