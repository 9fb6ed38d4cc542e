#include "engine/view/probe_square.hpp"

#include <fmt/format.h>

#include "engine/core/latency_record.hpp"

namespace headtrack::engine::view {

namespace {

// The square: nothing but the window's background once the probe flips it (the instructions are
// hidden then, so the whole view is one colour). A click asks for full screen and hides the cursor.
constexpr std::string_view kPage = R"PAGE(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>headtrack latency probe</title>
<style>
  html, body { margin: 0; height: 100%; background: rgb(128,128,128); cursor: none; overflow: hidden; }
  #help { position: absolute; left: 20px; top: 20px; font: 16px/1.4 sans-serif; color: rgb(20,20,20);
          cursor: default; max-width: 40em; }
</style>
</head>
<body>
<div id="help">headtrack latency probe: click for full screen, then point both cameras at this
  window, close enough that it fills their view. The probe turns it black and white by itself.
  <span id="status">waiting for the probe...</span></div>
<script>
"use strict";
let flip = 0;
const help = document.getElementById("help"), status = document.getElementById("status");
document.addEventListener("click", () => {
  if (document.documentElement.requestFullscreen) document.documentElement.requestFullscreen().catch(() => {});
});
function drawn(n) {
  // The callback of the next animation frame runs after the frame with the new colour was produced.
  requestAnimationFrame(() => requestAnimationFrame(() => {
    fetch("/api/probe/shown?flip=" + n, {method: "POST"}).catch(() => {});
  }));
}
async function poll() {
  for (;;) {
    try {
      const r = await fetch("/api/probe?after=" + flip, {cache: "no-store"});
      if (!r.ok) throw new Error(r.status);
      const s = await r.json();
      if (s.done) { help.style.display = ""; status.textContent = "the probe has finished."; 
                    document.body.style.background = "rgb(128,128,128)"; return; }
      if (s.flip > flip) {
        flip = s.flip;
        help.style.display = "none";
        document.body.style.background = s.white ? "#ffffff" : "#000000";
        drawn(flip);
      }
    } catch (e) {
      status.textContent = "the probe is not answering (" + e.message + ")";
      await new Promise(ok => setTimeout(ok, 500));
    }
  }
}
poll();
</script>
</body>
</html>
)PAGE";

}  // namespace

ProbeSquare::ProbeSquare(const Address& address) : server_(std::make_unique<Server>(address, *this)) {}

ProbeSquare::~ProbeSquare() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  server_.reset();  // the server's threads end before the state they read
}

void ProbeSquare::show(int64_t flip, bool white) {
  {
    std::lock_guard lock(mutex_);
    flip_ = flip;
    white_ = white;
  }
  changed_.notify_all();
}

void ProbeSquare::finish() {
  {
    std::lock_guard lock(mutex_);
    done_ = true;
  }
  changed_.notify_all();
}

bool ProbeSquare::wait_for_page(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [this] { return asked_; });
}

std::optional<int64_t> ProbeSquare::shown_ns(int64_t flip) const {
  std::lock_guard lock(mutex_);
  const auto it = shown_.find(flip);
  if (it == shown_.end()) return std::nullopt;
  return it->second;
}

std::string ProbeSquare::info_json() {
  return R"({"mode":"latency-probe"})";
}

std::string_view ProbeSquare::page() {
  return kPage;
}

std::optional<std::string> ProbeSquare::probe_wait(int64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!asked_) {
    asked_ = true;
    changed_.notify_all();
  }
  changed_.wait_for(lock, timeout, [&] { return stopping_ || done_ || flip_ > after; });
  return fmt::format(R"({{"flip":{},"white":{},"done":{}}})", flip_, white_ ? "true" : "false",
                     stopping_ || done_ ? "true" : "false");
}

bool ProbeSquare::probe_shown(int64_t flip) {
  const int64_t now = steady_now_ns();
  std::lock_guard lock(mutex_);
  // Only a flip the probe made, reported once (the first report counts).
  if (flip < 1 || flip > flip_) return true;
  if (shown_.size() < kShownKept) shown_.emplace(flip, now);
  return true;
}

}  // namespace headtrack::engine::view
