// `headtrack track`: the tracker over any source, poses to a CSV file and UDP (thesis chapter 5).
#include <fmt/format.h>

#include "cli.hpp"
#include "engine/core/latency_log.hpp"
#include "engine/flow/bodies.hpp"
#include "engine/flow/graph_runner.hpp"
#include "engine/output/udp_sender.hpp"
#include "io/frame_source.hpp"
#include "progress.hpp"
#include "track/pose_csv.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

struct TrackArgs {
  std::string input, user, profiles, poses, config, calib, shading, udp = "127.0.0.1:4242", udp_headtrack,
                                                                    latency_log;
  bool no_udp = false;
  bool serial = false;  // the serial runner instead of the graph
  int threads = 0;      // the graph's worker threads (0: every core)
  int64_t frames = -1;
};

void run_track(const TrackArgs& a) {
  const track::TrackerConfig config =
      a.config.empty() ? track::TrackerConfig{} : track::load_tracker_config(a.config);
  auto source = io::open_source(a.input);
  track::Rig rig = track::open_rig(a.input, source->size(),
                                   a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib),
                                   a.shading.empty() ? std::nullopt : std::optional<fs::path>(a.shading));
  const track::Profile profile = track::load_profile(a.profiles, a.user, rig.id);
  const auto background = track::load_background(a.profiles, source->size());
  track::Tracker tracker(profile, config, rig.rectification.Q, source->size(), background);

  std::optional<engine::output::PoseOutput> udp;
  if (!a.no_udp) {
    engine::output::UdpOutputConfig uc;
    try {
      uc.opentrack = engine::output::parse_endpoint(a.udp);
      uc.headtrack =
          a.udp_headtrack.empty()
              ? engine::output::Endpoint{uc.opentrack.host, static_cast<uint16_t>(uc.opentrack.port + 1)}
              : engine::output::parse_endpoint(a.udp_headtrack);
    } catch (const std::invalid_argument& e) {
      throw Error(std::string("--udp/--udp-headtrack: ") + e.what());
    }
    udp.emplace(uc);
  }
  std::optional<engine::LatencyLogWriter> latency;
  if (!a.latency_log.empty()) {
    engine::LatencyLogOptions lo;
    lo.source = source->describe();
    latency.emplace(a.latency_log, lo);
  }
  std::optional<track::PoseCsvWriter> csv;
  if (!a.poses.empty()) csv.emplace(a.poses);

  TerminalProgress progress;
  int64_t located = 0, valid = 0, tracking = 0, first_lock = -1;
  const int64_t total = a.frames >= 0 ? a.frames : source->frame_count();
  engine::flow::Outputs out;
  out.udp = udp ? &*udp : nullptr;
  out.latency = latency ? &*latency : nullptr;
  out.on_pose = [&](const engine::flow::FrameWork& w) {
    const track::Pose& p = w.pose;
    if (csv) csv->write(p);
    located += p.located;
    valid += p.valid;
    tracking += p.mode == track::Mode::kTrack;
    if (p.located && first_lock < 0) first_lock = p.frame_id;
    progress.show(fmt::format("tracking: frame {}/{} ({})", p.frame_id + 1, total, track::to_string(p.mode)));
  };
  engine::flow::RunStats stats;
  std::string runner;
  if (a.serial) {
    stats = engine::flow::run_serial(*source, rig, tracker, out, a.frames);
    runner = "serial runner";
  } else {
    engine::flow::GraphOptions go;
    go.threads = a.threads;
    const engine::flow::GraphStats gs = engine::flow::run_graph(*source, rig, tracker, out, go, a.frames);
    stats = gs;
    runner = fmt::format("flow graph, {} threads, {} frames in flight", gs.threads, go.tokens);
  }
  if (csv) csv->finish();
  uint64_t lost_records = 0;
  if (latency) lost_records = latency->close().lost;
  progress.show("tracking: done", true);
  fmt::print("{} frames in {:.2f} s ({:.0f} fps, {})\n", stats.frames, stats.seconds,
             stats.seconds > 0 ? static_cast<double>(stats.frames) / stats.seconds : 0.0, runner);
  fmt::print("face located in {} frames, 3D position in {}; tracking mode in {}; first lock at frame {}\n",
             located, valid, tracking, first_lock);
  if (csv) fmt::print("poses: {}\n", a.poses);
  if (latency) fmt::print("latency log: {} ({} records lost)\n", a.latency_log, lost_records);
}

void add_track_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("track", "Track a trained user: poses to a CSV file and over UDP");
  auto a = std::make_shared<TrackArgs>();
  cmd->add_option("--input", a->input, "Frames to track (DIR, video:L,R, sbs:F, images:L,R)")->required();
  cmd->add_option("--user", a->user, "The trained user")->required();
  cmd->add_option("--profiles", a->profiles, "The profiles folder")->required();
  cmd->add_option("--poses", a->poses, "Write one row per frame to this CSV file");
  cmd->add_option("--config", a->config,
                  "Tracker thresholds and ranges (YAML; defaults suit the simulator's rig)");
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->add_option("--udp", a->udp, "Where the opentrack packet goes (HOST:PORT)")
      ->default_val("127.0.0.1:4242");
  cmd->add_option("--udp-headtrack", a->udp_headtrack,
                  "Where the headtrack packet goes (default: the --udp host, port + 1)");
  cmd->add_flag("--no-udp", a->no_udp, "Send nothing over UDP");
  cmd->add_option("--latency-log", a->latency_log, "Write per-frame latency records to this file");
  cmd->add_option("--frames", a->frames, "Stop after this many frames")->check(CLI::PositiveNumber);
  auto* serial = cmd->add_flag("--serial", a->serial,
                               "Run every stage one after the other on one thread instead of the flow graph");
  cmd->add_option("--threads", a->threads, "Worker threads of the flow graph (default: every core)")
      ->check(CLI::Range(1, 1024))
      ->excludes(serial);
  cmd->callback([a] { run_track(*a); });
}

const CommandRegistration kRegistration{70, add_track_command};

}  // namespace
}  // namespace headtrack::app
