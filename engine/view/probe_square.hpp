// The latency probe's square (`headtrack latency-probe`, thesis 5.3.6, Sandin's method): a page, served
// by the view's server (server.hpp), that fills the whole browser window with black or white and flips
// when the probe says so. The page long-polls GET /api/probe?after=N; when a flip comes it paints the
// new colour and, once the browser has handed that frame to the compositor (two animation frames
// later), reports it with POST /api/probe/shown?flip=N. The probe measures from the moment it
// commands a flip (show()); the page's report says how much of that is the browser's share. Neither
// sees when the monitor actually lights up: its own latency (scan-out, pixel response) is part of
// what the cameras see and so of the probe's input latency.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "engine/view/server.hpp"

namespace headtrack::engine::view {

class ProbeSquare final : public Backend {
 public:
  // Starts serving the square (std::runtime_error naming the address when it cannot listen). The page
  // starts grey with a line of instructions, until the first flip.
  explicit ProbeSquare(const Address& address);
  ~ProbeSquare() override;
  ProbeSquare(const ProbeSquare&) = delete;
  ProbeSquare& operator=(const ProbeSquare&) = delete;

  std::string url() const { return server_->url(); }
  int port() const { return server_->port(); }

  // Shows flip `flip` (1, 2, ..., increasing): white or black. Wakes the page's waiting request.
  void show(int64_t flip, bool white);
  // The probe has finished: the page says so and turns grey again.
  void finish();
  // Waits up to `timeout` until a page has asked for the square (true), or gives up (false).
  bool wait_for_page(std::chrono::milliseconds timeout);
  // When a page reported drawing `flip` (steady clock ns, engine::steady_now_ns), if it has.
  std::optional<int64_t> shown_ns(int64_t flip) const;

  // Backend: the square's page and its two calls; the view's own endpoints answer "none" (404).
  std::string info_json() override;
  std::optional<std::string> state_json(int64_t) override { return std::nullopt; }
  std::shared_ptr<const std::string> image(Side, int64_t, ImageFormat) override { return nullptr; }
  std::optional<int64_t> wait_newer(int64_t, std::chrono::milliseconds) override { return std::nullopt; }
  std::string_view page() override;
  std::optional<std::string> probe_wait(int64_t after, std::chrono::milliseconds timeout) override;
  bool probe_shown(int64_t flip) override;

  static constexpr int kShownKept = 100000;  // flips whose report is kept

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  int64_t flip_ = 0;
  bool white_ = false;
  bool asked_ = false;
  bool stopping_ = false;
  bool done_ = false;
  std::map<int64_t, int64_t> shown_;
  std::unique_ptr<Server> server_;
};

}  // namespace headtrack::engine::view
