// What `track` and `latency-probe` set alike from their flags: the input and its cameras, the rig and
// shading calibrations, the profiles and user, the tracker config and the UDP outputs. Each command adds
// its own (track: pacing, regions of interest, DDS, the view; the probe: its priorities) to the result.
#pragma once

#include <string>

#include "cli.hpp"
#include "engine/flow/session.hpp"
#include "engine/output/udp_sender.hpp"
#include "log.hpp"
#include "track/tracker.hpp"

namespace headtrack::app {

// Args: the command's flags (input, fps, realtime, calib, shading, profiles, user, config, no_udp, udp,
// udp_headtrack). A malformed --udp or --udp-headtrack is a UsageError.
template <typename Args>
engine::flow::SessionDescription tracking_session(const Args& a) {
  engine::flow::SessionDescription d;
  d.input = a.input;
  capture::CaptureOptions& co = d.input_options.cameras;
  if (a.fps > 0) co.fps = a.fps;
  co.realtime_priority = a.realtime;
  // Each change of frame rate, once, on its own line (the progress line is cleared first).
  co.log = [](const std::string& line) { log::info_line(line); };
  if (!a.calib.empty()) d.calib = a.calib;
  if (!a.shading.empty()) d.shading = a.shading;
  d.profiles = a.profiles;
  d.user = a.user;
  if (!a.config.empty()) d.tracker = track::load_tracker_config(a.config);
  if (!a.no_udp) {
    try {
      d.udp = engine::output::udp_config(a.udp, a.udp_headtrack);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--udp/--udp-headtrack: ") + e.what());
    }
  }
  return d;
}

}  // namespace headtrack::app
