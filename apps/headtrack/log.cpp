#include "log.hpp"

#include <spdlog/sinks/base_sink.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>

namespace headtrack::app::log {
namespace {

std::atomic<Level> g_level{Level::normal};
std::atomic<bool> g_progress_drawn{false};

// stderr, one line per message; a progress line on the terminal is wiped first.
class StderrSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    if (g_progress_drawn.exchange(false)) std::fputs("\r\x1b[K", stderr);
    std::fwrite(line.data(), 1, line.size(), stderr);
    std::fflush(stderr);
  }
  void flush_() override { std::fflush(stderr); }
};

spdlog::level::level_enum spdlog_level(Level l) {
  switch (l) {
    case Level::quiet:
      return spdlog::level::warn;
    case Level::verbose:
      return spdlog::level::debug;
    case Level::normal:
      break;
  }
  return spdlog::level::info;
}

void install(Level l) {
  auto logger = std::make_shared<spdlog::logger>("headtrack", std::make_shared<StderrSink>());
  logger->set_pattern("headtrack: %l: %v");
  logger->set_level(spdlog_level(l));
  spdlog::set_default_logger(std::move(logger));
}

// Before main() parses the flags, messages go out at the normal level in the same format.
const bool g_installed = [] {
  install(Level::normal);
  return true;
}();

}  // namespace

void init(Level level) {
  g_level.store(level);
  spdlog::default_logger()->set_level(spdlog_level(level));
}

Level level() {
  return g_level.load();
}

void set_progress_drawn(bool drawn) {
  g_progress_drawn.store(drawn);
}

}  // namespace headtrack::app::log
