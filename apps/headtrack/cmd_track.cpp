// `headtrack track`: the tracker over any source, poses to a CSV file and UDP (thesis chapter 5).
// Live cameras (NAME:LEFT,RIGHT of a camera backend) run the graph in live mode (a frame that finds the graph
// full is dropped at the head), optionally with region-of-interest feedback (--roi-margin) and a higher frame
// rate while a region is held (--roi-fps), until --frames or Ctrl-C; the end report says what became of
// every frame the cameras delivered and how many pairs were read at which rate.
#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>

#include "capture/backend.hpp"
#include "capture/capture_types.hpp"
#include "cli.hpp"
#include "engine/core/latency_record.hpp"
#include "engine/flow/session.hpp"
#include "engine/output/udp_sender.hpp"
#include "engine/view/live_view.hpp"
#include "headtrack/kernels/cpu.hpp"
#include "input/open_input.hpp"
#include "interrupt.hpp"
#include "log.hpp"
#include "prediction/pose_predictor.hpp"
#include "progress.hpp"
#include "track/tracker.hpp"
#include "tracking_session.hpp"
#include "view_page.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

struct TrackArgs {
  std::string input, user, profiles, poses, config, calib, shading, udp = "127.0.0.1:4242", udp_headtrack,
                                                                    latency_log, view;
  bool no_udp = false;
  bool dds = false;  // --dds given (with or without a topic)
  std::string dds_topic, dds_frame = "headtrack";
  bool dds_reliable = false;
  int dds_wait = 0;
  bool serial = false;  // the serial runner instead of the graph
  int threads = 0;      // the graph's worker threads (0: every core)
  int64_t frames = -1;
  double fps = 0;                       // cameras: their rate (0: the capture default)
  int realtime = 0;                     // cameras: SCHED_FIFO priority of the stream threads (0: normal)
  int roi_margin = -1;                  // >= 0: region-of-interest feedback with this margin (cameras)
  double roi_fps = -1;                  // >= 0 given: the cameras' rate while a region is held (0: fps)
  std::string camera_clock = "camera";  // or "realtime": camera timestamps are this host's CLOCK_REALTIME
  std::string recognizer = "som";       // or "lamstar": chapter 6's detector locks on (session.hpp)
  double pace = 0;                      // > 0: replay at this multiple of the recorded pace (io::PacedSource)
  double predict_ms = -1;               // >= 0: send the position predicted this far ahead
  std::string predictor = "velocity";   // the motion model (prediction/pose_predictor.hpp)
  int max_users = 1;                    // users tracked at once (Tracker::set_max_users)
  bool recognize_apart = false;         // live: recognition beside the frames (deferred)
};

// Ctrl-C or SIGTERM ends a live run cleanly (the poses file and the latency log are finished): the
// signal makes the session's camera reads return false.
std::atomic<engine::flow::Session*> g_live_session{nullptr};
void stop_live_session() {
  if (auto* session = g_live_session.load()) session->request_stop();  // atomic stores: signal-safe
}

// The calibration a run uses (for --verbose).
std::string rig_calibration_file(const TrackArgs& a) {
  const auto f =
      track::find_calibration(a.input, a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib));
  return f ? f->string() : std::string("none");
}

// The config in force on one line (for --verbose).
std::string config_line(const track::TrackerConfig& c) {
  std::string s;
  for (const auto& f : track::tracker_config_fields())
    s += fmt::format("{}{}={:g}", s.empty() ? "" : " ", f.name, f.value(c));
  return s;
}

// What became of every frame the cameras delivered: received = 2 x paired + dropped + waiting.
void print_capture_report(const capture::CaptureStats& s) {
  std::string by_reason;
  for (size_t i = 0; i < s.dropped.size(); ++i)
    by_reason += fmt::format("{}{} {}", i ? ", " : "",
                             capture::frame_drop_name(static_cast<capture::FrameDrop>(i)), s.dropped[i]);
  fmt::print("capture: received left {} right {}, paired {}, dropped {} ({}), waiting {}\n",
             s.cameras[0].received, s.cameras[1].received, s.paired, s.dropped_total(), by_reason, s.waiting);
  fmt::print("capture: {} region changes, {} pairs read through a region of interest\n", s.region_changes,
             s.windowed_pairs);
  fmt::print(
      "capture: {} frames handed to the tracker without a copy (full frames), {} copied (regions, "
      "side-by-side halves)\n",
      s.lent, s.copied);
  // A move (same size, new offsets) is written while the camera streams; the other changes, and changes
  // of frame rate, stop and restart it.
  fmt::print("capture: {} region moves while streaming, {} acquisition restarts (each camera counted)\n",
             s.region_moves, s.restarts);
  // The rates both cameras ran at and the pairs read at each (by the regions their halves were read
  // through).
  for (const auto& r : s.rates)
    fmt::print("capture: at {:g} fps (cameras took {:g} / {:g}): {} pairs, set {} times\n", r.asked,
               r.taken[0], r.taken[1], r.pairs, r.times_set);
  fmt::print("capture: {} frame rate changes, {} pairs read across a change\n", s.rate_changes,
             s.rate_unknown);
  for (const auto& c : s.cameras)
    if (c.refused_packets > 0)
      fmt::print("camera {}: {} stream packets refused (not from the camera, malformed, or no room)\n",
                 c.name, c.refused_packets);
  for (const auto& c : s.cameras) {
    if (c.disconnects == 0 && c.last_error.empty()) continue;
    std::string causes;
    for (const auto& [cause, n] : c.disconnects_by_cause)
      causes += fmt::format("{}{} {}", causes.empty() ? " (" : ", ", cause, n);
    fmt::print("camera {}: {} disconnects{}, {} reconnects{}\n", c.name, c.disconnects,
               causes.empty() ? "" : causes + ")", c.reconnects,
               c.last_error.empty() ? "" : ", last error: " + c.last_error);
  }
}

void run_track(const TrackArgs& a) {
  if (a.roi_fps >= 0 && a.roi_margin < 0)
    throw UsageError(
        "--roi-fps needs --roi-margin: the region rate is the cameras' rate while they read a region "
        "of interest");
  if (a.pace > 0 && input::is_camera_input(a.input))
    throw UsageError("--pace replays a recording at its own rate; live cameras keep theirs: " + a.input);
  if (a.roi_margin >= 0 && (!input::is_camera_input(a.input) ||
                            capture::parse_camera_spec(a.input).layout != capture::CameraSpec::Layout::kPair))
    throw UsageError(
        "--roi-margin: regions of interest need two live cameras (--input NAME:LEFT,RIGHT), not " + a.input);
  if (a.roi_margin >= 0 && a.serial)
    throw UsageError("--roi-margin needs the flow graph (leave out --serial)");
  if (a.max_users > 1) {
    // Several users at once need several users: a list of at least that many, or `all` holding them.
    const std::size_t listed = a.user == "all" ? 0 : engine::flow::parse_user_list(a.user).size();
    if (a.user != "all" && listed < 2)
      throw UsageError(
          fmt::format("--max-users {} tracks several users at once: give them with --user all "
                      "or a list a,b,c (--user {} is one)",
                      a.max_users, a.user));
    const std::size_t loaded = listed > 0 ? listed : engine::flow::session_users(a.profiles, a.user).size();
    if (static_cast<std::size_t>(a.max_users) > loaded)
      throw UsageError(fmt::format("--max-users {}: more than the {} users {} (--user {})", a.max_users,
                                   loaded, listed > 0 ? "listed" : "in " + a.profiles, a.user));
    if (a.roi_margin >= 0)
      throw UsageError(
          "--max-users with --roi-margin: the cameras' region follows one face and would cut "
          "the others out");
    if (a.recognizer == "lamstar")
      throw UsageError("--max-users: the LAMSTAR recognizer (--recognizer lamstar) tracks one user");
  }
  engine::flow::SessionDescription d = tracking_session(a);
  d.max_users = a.max_users;
  d.input_options.files.fps = a.fps;
  d.pace = a.pace;
  d.input_options.cameras.roi_fps = std::max(0.0, a.roi_fps);
  if (!a.no_udp) {
    d.udp_warning = [](const std::string& line) {
      std::fprintf(stderr, "%sheadtrack: warning: %s\n", ::isatty(STDERR_FILENO) != 0 ? "\r\x1b[K" : "",
                   line.c_str());
    };
  }
  if (a.dds) {
    engine::output::DdsOutputConfig c;
    if (!a.dds_topic.empty()) c.topic = a.dds_topic;
    c.frame_id = a.dds_frame;
    if (a.dds_reliable) c.reliability = engine::output::DdsReliability::reliable;
    c.wait_for_readers = a.dds_wait;
    try {
      (void)engine::output::dds_topic_name(c.topic);
      c.domain = engine::output::ros_domain_id();
    } catch (const std::invalid_argument& e) {
      throw Error(std::string("--dds: ") + e.what());
    }
    d.dds = c;
  }
  if (!a.poses.empty()) d.poses = a.poses;
  if (!a.latency_log.empty()) d.latency_log = a.latency_log;
  d.camera_clock_is_host = a.camera_clock == "realtime";
  d.roi_margin = a.roi_margin;
  d.serial = a.serial;
  d.graph.threads = a.threads;
  d.graph.capture_priority = a.realtime;
  // The workers one below the threads that receive and read the frames, so those always get a core.
  d.graph.worker_priority = a.realtime > 0 ? std::max(1, a.realtime - 1) : 0;
  d.graph.defer_recognition = a.recognize_apart;
  d.max_frames = a.frames;
  std::shared_ptr<engine::view::LiveView> page;  // --view: the live page, a tap on the session
  if (!a.view.empty()) d.tap = engine::view::live_view_tap({view_address(a.view)}, &page);
  d.lamstar_recognizer = a.recognizer == "lamstar";
  if (a.predict_ms >= 0) {
    prediction::PredictorConfig pc;
    pc.model = *prediction::parse_motion_model(a.predictor);  // CLI11 checked the name
    pc.ahead_s = a.predict_ms / 1000;
    d.predict = pc;
  }

  std::optional<engine::flow::Session> session;
  try {
    session.emplace(d);
  } catch (const capture::RegionRateError& e) {
    throw Error(std::string("--roi-fps ") + fmt::format("{:g}", a.roi_fps) + ": " + e.what());
  }
  const bool live = session->is_live();
  const io::FrameSource& source = session->source();
  log::debug("source {}: {}x{}, {:g} fps, {}", source.describe(), source.size().width, source.size().height,
             source.fps(), live ? "live" : fmt::format("{} frames", source.frame_count()));
  if (a.pace > 0) log::debug("paced at {:g} x the recorded rate", a.pace);
  const track::Rig& rig = session->rig();
  log::debug("calibration {}: focal {:.2f} px, baseline {:.2f}{}", rig_calibration_file(a),
             rig.rectification.focal_px, rig.rectification.baseline,
             a.shading.empty() ? "" : ", shading " + a.shading);
  for (int i = 0; i < session->tracker().user_count(); ++i) {
    const track::Profile& u = session->tracker().user_profile(i);
    log::debug("profile {} in {}: face {}x{}{}{}", u.user, a.profiles, u.face.width, u.face.height,
               u.bank_count() < 2 ? std::string()
                                  : fmt::format(", {} recognizer banks ({})", u.bank_count(),
                                                track::to_string(u.bank_split)),
               session->tracker().user_count() < 2
                   ? std::string()
                   : fmt::format("; its recognizer on the other users' faces: {:.3f} % left, {:.3f} % right",
                                 session->tracker().impostor_level(i, Side::kLeft),
                                 session->tracker().impostor_level(i, Side::kRight)));
  }
  log::debug("tracker config {}: {}", a.config.empty() ? "the defaults" : a.config, config_line(d.tracker));
  log::debug("kernels: {}", kernels::level_name(kernels::active_level()));
  if (d.udp)
    log::debug("UDP: opentrack packets to {}, headtrack packets to {}", d.udp->opentrack.to_string(),
               d.udp->headtrack ? d.udp->headtrack->to_string() : std::string("nowhere"));
  if (page) {
    fmt::print("view: {}\n", page->url());
    std::fflush(stdout);
  }
  TerminalProgress progress(/*interruptible=*/false);  // a signal stops the session instead
  const auto started = std::chrono::steady_clock::now();
  const int64_t total = a.frames >= 0 ? a.frames : source.frame_count();
  engine::flow::SessionResult r;
  {
    std::optional<InterruptGuard> signals;
    g_live_session.store(&*session);
    // Ctrl-C or SIGTERM ends the run as the end of the input would: the frames read so far are finished,
    // the outputs closed and the report printed (then main exits 130/143).
    signals.emplace(&stop_live_session);
    r = session->run([&](const engine::flow::FrameWork& w) {
      progress.show(tracking_progress(w.pose.frame_id + 1, total, seconds_since(started),
                                      headtrack::to_string(w.pose.mode)));
    });
    signals.reset();
    g_live_session.store(nullptr);
  }
  progress.show("tracking: done", true);
  const auto& stats = r.run;
  fmt::print("{} frames in {:.2f} s ({:.0f} fps, {})\n", stats.frames, stats.seconds,
             stats.seconds > 0 ? static_cast<double>(stats.frames) / stats.seconds : 0.0, r.runner);
  fmt::print("face located in {} frames, 3D position in {}; tracking mode in {}; first lock at frame {}\n",
             r.located, r.valid, r.tracking, r.first_lock);
  if (stats.deferred)
    fmt::print(
        "recognition apart from the frames (live): {} recognitions, {} frames out not located while one "
        "ran (mode pending)\n",
        stats.recognitions, stats.pending);
  if (a.max_users > 1)
    fmt::print(
        "users at once: up to {} tracked in the same frames, a poses row and a headtrack packet "
        "each per frame; the opentrack packet follows the first track\n",
        a.max_users);
  if (r.located_by_user.size() > 1) {
    std::string who;
    for (const auto& [name, frames] : r.located_by_user)
      who += fmt::format("{}{} {}", who.empty() ? "" : ", ", name, frames);
    fmt::print("users: frames located on each of the {} users: {}\n", r.located_by_user.size(), who);
  }
  if (interrupted())
    fmt::print("interrupted by {}: the outputs hold the {} frames processed\n", interrupt_name(),
               stats.frames);
  if (d.poses) fmt::print("poses: {}\n", a.poses);
  if (d.predict)
    fmt::print(
        "prediction: the {} model, {:g} ms ahead of each frame's camera time, in the opentrack packet\n",
        prediction::to_string(d.predict->model), a.predict_ms);
  if (!r.udp.empty()) fmt::print("{}", r.udp);
  if (d.latency_log) fmt::print("latency log: {} ({} records lost)\n", a.latency_log, r.latency_lost);
  if (d.dds)
    fmt::print("dds: {} poses on {}, {} states on {}, {} writes failed (domain {}, frame_id {})\n",
               r.dds_poses_sent, engine::output::dds_topic_name(d.dds->topic), r.dds_states_sent,
               engine::output::dds_state_topic_name(d.dds->topic), r.dds_failed, *d.dds->domain,
               d.dds->frame_id);
  if (r.paced)
    fmt::print("paced at {:g} x the recorded rate: {} frames late by more than 2 ms (latest {:.1f} ms)\n",
               a.pace, r.paced->late, static_cast<double>(r.paced->max_late_ns) / 1e6);
  if (live) {
    std::string heads;
    for (size_t i = 1; i < stats.dropped.size(); ++i)
      heads += fmt::format("{}{} {}", i > 1 ? ", " : "",
                           engine::drop_reason_name(static_cast<engine::DropReason>(i)), stats.dropped[i]);
    fmt::print("graph: {} pairs read, {} processed, {} dropped at the head ({})\n",
               stats.frames + stats.dropped_total(), stats.frames, stats.dropped_total(), heads);
  }
  if (r.capture) print_capture_report(*r.capture);
  if (r.regions)
    fmt::print("regions of interest: {} changes, {} back to the full frame, {} moves (both sizes kept)\n",
               r.regions->changes, r.regions->full_frame_returns, r.regions->moves);
  if (page && !live) serve_until_interrupted("the run ended; the page shows its last frame", page->url());
}

void add_track_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("track", "Track a trained user: poses to a CSV file and over UDP");
  auto a = std::make_shared<TrackArgs>();
  cmd->add_option("--input", a->input, "Frames to track: " + input::input_spellings())->required();
  cmd->add_option("--user", a->user,
                  "The trained user; several (the user database): a list a,b,c or all (every profile in "
                  "--profiles): the tracker names which of them is in view (headtrack packet, poses "
                  "file's user column), and nobody for an untrained face")
      ->required()
      ->check([](const std::string& spec) -> std::string {
        if (spec == "all") return {};
        try {
          engine::flow::parse_user_list(spec);
          return {};
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
      });
  cmd->add_option("--profiles", a->profiles, "The profiles folder")->required();
  cmd->add_option("--max-users", a->max_users,
                  "Track up to this many of the --user users at once (multi-user VR; default 1), each with "
                  "its own window, stereo match and smoothing, lost and found again on its own; the users "
                  "not tracked are recognized with the tracked faces masked out, so nobody is tracked twice. "
                  "Each frame gives a poses row and a headtrack packet per track (naming its user, or "
                  "nobody while that track is free); the opentrack packet, DDS and --predict-ms follow the "
                  "first track (a free first track takes the next lock); not with --roi-margin")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--poses", a->poses,
                  "Write one row per frame (one per track with --max-users) to this CSV file");
  cmd->add_option(
      "--config", a->config,
      "Tracker thresholds and ranges (YAML; defaults suit the simulator's rig): `headtrack config "
      "defaults` prints every field with its default and range");
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->add_option("--udp", a->udp, "Where the opentrack packet goes (HOST:PORT)")
      ->default_val("127.0.0.1:4242");
  cmd->add_option("--udp-headtrack", a->udp_headtrack,
                  "Where the headtrack packet goes (default: the --udp host, port + 1)");
  cmd->add_flag("--no-udp", a->no_udp, "Send nothing over UDP");
  auto* dds =
      cmd->add_option("--dds", a->dds_topic,
                      "Publish every pose on DDS (Cyclone DDS) as a ROS 2 geometry_msgs/msg/PoseStamped "
                      "on this ROS 2 topic (default headtrack/pose, DDS topic rt/headtrack/pose; metres, "
                      "the rig's optical frame, stamp the camera time) and headtrack_msgs/msg/TrackState "
                      "on TOPIC/state; domain ROS_DOMAIN_ID, network CYCLONEDDS_URI")
          ->expected(0, 1);
  cmd->add_option("--dds-frame", a->dds_frame, "The rig's name: header.frame_id of the DDS samples")
      ->capture_default_str()
      ->needs(dds);
  cmd->add_flag("--dds-reliable", a->dds_reliable,
                "DDS reliable, keep-all QoS (every sample reaches the readers; a write waits while they are "
                "behind) instead of best effort, keep last")
      ->needs(dds);
  cmd->add_option("--dds-wait", a->dds_wait,
                  "Before the first frame, wait (up to 10 s) until this many readers have matched, those of "
                  "the pose and the "
                  "state topic counted together")
      ->check(CLI::Range(1, 1000))
      ->needs(dds);
  cmd->add_option("--latency-log", a->latency_log, "Write per-frame latency records to this file");
  cmd->add_option("--frames", a->frames,
                  "Stop after this many frames (live: pairs read, dropped ones included)")
      ->check(whole_at_least(1));
  cmd->add_option("--fps", a->fps, "Frame rate the cameras are set to (aravis inputs; default 200)")
      ->check(CLI::Range(0.1, 100000.0));
  cmd->add_option(
         "--realtime", a->realtime,
         "Cameras: run the threads that receive their packets and the thread that reads the pairs "
         "SCHED_FIFO at this priority, the graph's worker threads at one below it (1-99; needs root)")
      ->check(CLI::Range(1, 99));
  cmd->add_option(
         "--roi-margin", a->roi_margin,
         "Region-of-interest feedback (two cameras, NAME:LEFT,RIGHT): while tracking, the cameras read only "
         "the "
         "area around the predicted face plus this margin in pixels; the full frame when the face is lost. "
         "A region keeps its size while the face fits in it and moves with it (written while the cameras "
         "stream, where they allow it); a new size restarts their acquisition")
      ->check(CLI::Range(0, 100000));
  cmd->add_option(
         "--roi-fps", a->roi_fps,
         "With --roi-margin: the cameras' frame rate while they read a region (at most what each camera "
         "allows at its region, the lower of the two; the --fps rate again at the full frame); 0: keep --fps")
      ->check(CLI::Range(0.0, 100000.0));
  cmd->add_option(
         "--camera-clock", a->camera_clock,
         "camera: the cameras' timestamps are on their own clock; realtime: on this host's wall clock "
         "(Aravis's fake cameras), so the latency log has camera -> output")
      ->check(CLI::IsMember({"camera", "realtime"}))
      ->capture_default_str();
  add_view_option(cmd, a->view);
  cmd->add_option(
         "--recognizer", a->recognizer,
         "som: the profile's SOM recognizers lock on the user (thesis 5.2); lamstar: its LAMSTAR detector "
         "(thesis chapter 6; a profile trained with `train --recognizer lamstar`) does; tracking is the SOM "
         "detector's and tracker's either way")
      ->check(CLI::IsMember({"som", "lamstar"}))
      ->capture_default_str();
  cmd->add_flag("--pace{1}", a->pace,
                "Replay the recording at its own frame rate (each frame handed to the tracker at its "
                "timestamp), to drive opentrack or a display in real time; --pace=2 twice as fast, "
                "--pace=0.5 half (default: as fast as it goes)")
      ->check(CLI::Range(0.01, 100.0));
  auto* predict =
      cmd->add_option(
             "--predict-ms", a->predict_ms,
             "Send the head's position predicted this many ms after each frame's camera time (the "
             "display's own latency; 0-1000): the opentrack packet carries it; the headtrack packet, the "
             "poses file and DDS keep the smoothed position")
          ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option(
         "--predictor", a->predictor,
         "With --predict-ms, the motion model: velocity (a Kalman filter, constant velocity; default), "
         "acceleration (constant acceleration), linear (the thesis's last step, stretched in time), none")
      ->check(CLI::IsMember({"velocity", "acceleration", "linear", "none"}))
      ->needs(predict);
  auto* serial = cmd->add_flag("--serial", a->serial,
                               "Run every stage one after the other on one thread instead of the flow graph");
  cmd->add_flag("--recognize-apart", a->recognize_apart,
                "Live cameras, one user: a frame that needs recognition goes out at once, not located, its "
                "recognition runs beside the next frames (out not located, mode pending), and the first "
                "frame after it adopts the lock and is tracked. Default: recognize inside the frame that "
                "needs it, as a recording does (the frames behind it wait)");
  cmd->add_option("--threads", a->threads, "Worker threads of the flow graph (default: every core)")
      ->check(CLI::Range(1, 1024))
      ->excludes(serial);
  cmd->callback([a, dds] {
    a->dds = dds->count() > 0;
    run_track(*a);
  });
}

const CommandRegistration kTrackRegistration{70, add_track_command};

}  // namespace
}  // namespace headtrack::app
