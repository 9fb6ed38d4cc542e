// `headtrack fake-cameras --recording DIR --fps N`: serves a recording as two GigE Vision cameras
// (Aravis's fake camera, images from the recording, looping) until SIGINT or SIGTERM.
// The fake cameras are the Aravis backend's (capture/aravis/fake_cameras.hpp): apps/headtrack/CMakeLists.txt
// builds this file only with that backend, so without it the subcommand does not exist.
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "capture/aravis/fake_cameras.hpp"
#include "cli.hpp"
#include "interrupt.hpp"
#include "io/frame_source.hpp"

namespace headtrack::app {

namespace {

struct FakeCamerasOptions {
  std::string recording;
  double fps = 200;
  std::string left_address = "127.0.0.1";
  std::string right_address = "127.0.0.2";
  std::string left_serial = "HT-LEFT";
  std::string right_serial = "HT-RIGHT";
  std::string only;  // "", "left" or "right"
  double lost_packet_ratio = 0;
  bool without_mono8 = false;
  int line_time_us = 0;
  bool lock_offsets = false;
  int realtime_priority = 0;
  int64_t max_frames = 2000;
};

void run_fake_cameras(const FakeCamerasOptions& o) {
  std::unique_ptr<io::FrameSource> source;
  try {
    source = io::open_source(o.recording);
  } catch (const io::InputError& e) {
    throw Error(std::string("--recording: ") + e.what());
  }
  capture::FrameLoop left, right;
  capture::load_frame_loops(*source, o.max_frames, left, right);

  capture::FakeCameraOptions fo;
  fo.fps = o.fps;
  fo.lost_packet_ratio = o.lost_packet_ratio;
  fo.without_mono8 = o.without_mono8;
  fo.line_time_us = o.line_time_us;
  fo.offsets_locked_while_streaming = o.lock_offsets;
  fo.realtime_priority = o.realtime_priority;
  // Triggered together, the two cameras image one moment.
  fo.trigger_moments = capture::shared_trigger_moments(o.fps);

  // Signals before the cameras start, so an early SIGTERM still ends in a clean exit.
  const InterruptGuard interrupts;

  std::vector<std::unique_ptr<capture::FakeCamera>> cameras;
  std::vector<std::string> sides;
  if (o.only != "right") {
    cameras.push_back(std::make_unique<capture::FakeCamera>(left, o.left_address, o.left_serial, fo));
    sides.emplace_back("left");
  }
  if (o.only != "left") {
    cameras.push_back(std::make_unique<capture::FakeCamera>(right, o.right_address, o.right_serial, fo));
    sides.emplace_back("right");
  }
  const cv::Size size = left->front().size();
  for (size_t i = 0; i < cameras.size(); ++i)
    fmt::print(
        "{} camera: serial {} at {} ({}x{} Mono8, {} fps until a client sets a rate, {} frames looping at {} "
        "fps)\n",
        sides[i], cameras[i]->serial(), cameras[i]->address(), size.width, size.height, o.fps, left->size(),
        o.fps);
  if (o.only.empty())
    fmt::print(
        "open them with: headtrack track --input aravis:{},{}   or arv-viewer-0.8 (in this network "
        "namespace)\n",
        o.left_address, o.right_address);
  fmt::print("serving until interrupted (Ctrl-C)\n");
  std::fflush(stdout);

  while (!InterruptGuard::interrupted()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (size_t i = 0; i < cameras.size(); ++i)
    fmt::print("{} camera: {} frames sent\n", sides[i], cameras[i]->frames_sent());
  cameras.clear();
  fmt::print("stopped\n");
  std::fflush(stdout);
}

void add_fake_cameras_command(CLI::App& app) {
  auto opts = std::make_shared<FakeCamerasOptions>();
  auto* cmd = app.add_subcommand("fake-cameras",
                                 "Serve a recording as two GigE Vision cameras (Aravis fake cameras on two "
                                 "loopback addresses: run inside "
                                 "a network namespace made by scripts/netns)");
  cmd->add_option("--recording", opts->recording,
                  "Recording folder (or any --input spelling) to serve, looping")
      ->required();
  cmd->add_option("--fps", opts->fps,
                  "The recording's frame rate: each camera's rate until a client sets its own (0.1 to 1000; "
                  "at any rate a camera sends the recording's frame of that moment, timestamp / (1/fps))")
      ->check(CLI::Range(0.1, 1000.0));
  cmd->add_option("--left-address", opts->left_address, "IPv4 address of the left camera")
      ->capture_default_str();
  cmd->add_option("--right-address", opts->right_address, "IPv4 address of the right camera")
      ->capture_default_str();
  cmd->add_option("--left-serial", opts->left_serial, "Serial number of the left camera")
      ->capture_default_str();
  cmd->add_option("--right-serial", opts->right_serial, "Serial number of the right camera")
      ->capture_default_str();
  cmd->add_option("--only", opts->only,
                  "Serve only the left or only the right camera (one process per camera)")
      ->check(CLI::IsMember({"left", "right"}));
  cmd->add_option("--lost-packet-ratio", opts->lost_packet_ratio,
                  "Fraction of stream packets not sent (a lossy link), 0 to 1")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--without-mono8", opts->without_mono8,
                "Describe cameras that do not offer Mono8 (to see a client refuse them)");
  cmd->add_option(
         "--line-time-us", opts->line_time_us,
         "Describe a sensor readout limit: the shortest frame period is max(1000 us, height x this), "
         "so a client's upper frame rate rises as its region of interest gets shorter (1-10000)")
      ->check(CLI::Range(1, 10000));
  cmd->add_flag("--lock-offsets", opts->lock_offsets,
                "Describe OffsetX/OffsetY as locked while the cameras acquire (as on some real cameras): a "
                "client must stop acquisition to move its region of interest");
  cmd->add_option(
         "--realtime", opts->realtime_priority,
         "Run each camera's thread SCHED_FIFO at this priority (1-99; needs root): steadier frame pacing "
         "on a busy machine")
      ->check(CLI::Range(1, 99));
  cmd->add_option("--max-frames", opts->max_frames, "Load at most this many frames of the recording")
      ->check(whole_at_least(1))
      ->capture_default_str();
  cmd->callback([opts] {
    if (!opts->only.empty() || opts->left_address != opts->right_address) {
      run_fake_cameras(*opts);
      return;
    }
    throw UsageError("--left-address and --right-address are both " + opts->left_address +
                     ": two cameras need two addresses (see scripts/netns)");
  });
}

const CommandRegistration kFakeCamerasRegistration{80, add_fake_cameras_command};

}  // namespace
}  // namespace headtrack::app
