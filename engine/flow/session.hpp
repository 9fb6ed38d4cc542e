// One tracking session, built in one place (Kimera-VIO's pipeline constructor is the model): the input,
// the rig, the user's profile and background snapshot, the tracker, the outputs (poses CSV, UDP,
// latency log) and, for live cameras that take them, the region-of-interest feedback edge from the
// output back to the cameras. `headtrack track`, `headtrack demo`, the tests and bench_pipeline all
// build their runs here, so where a frame goes from capture to UDP is read in this file and in
// graph_runner.hpp:
//
//   input (stages/input: files or a camera backend)
//     -> run_graph / run_serial (graph_runner.hpp: front ends, tracker, output)
//     -> outputs: UDP packets, latency log, poses CSV, the caller's on_pose
//     -> region feedback (region_feedback.hpp) -> the live source's next read
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "capture/capture_types.hpp"
#include "engine/core/latency_log.hpp"
#include "engine/flow/frame_tap.hpp"
#include "engine/flow/graph_runner.hpp"
#include "engine/flow/region_feedback.hpp"
#include "engine/output/dds_output.hpp"
#include "engine/output/udp_sender.hpp"
#include "input/open_input.hpp"
#include "io/paced_source.hpp"
#include "prediction/pose_predictor.hpp"
#include "track/pose_csv.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"

namespace headtrack::engine::flow {

class Session;

struct SessionDescription {
  // The input: a spelling of stages/input (a recording, videos, images, or cameras NAME:LEFT,RIGHT).
  std::string input;
  input::InputOptions input_options;
  // > 0: a recording is handed to the runner at its own frame rate times this (io::PacedSource: frame
  // i at its timestamp / pace), to drive opentrack or a display in real time; 0: as fast as it goes.
  // Live cameras keep their own rate (refused).
  double pace = 0;
  // The rig: the stereo calibration (default: calib.yml of a recording) and a shading calibration.
  std::optional<std::filesystem::path> calib;
  std::optional<std::filesystem::path> shading;
  // The user: their profile and the background snapshot in `profiles`. Several users (the user
  // database): a list "a,b,c" or "all" (every profile in `profiles`, by name); the tracker then names
  // which of them it locks on (track/tracker.hpp).
  std::filesystem::path profiles;
  std::string user;
  track::TrackerConfig tracker;
  // How many of the users are tracked at once (Tracker::set_max_users; track --max-users): 1 to the
  // number of users. Each track's pose is a row of the poses file and a headtrack packet of its own; the
  // opentrack packet, DDS, the prediction, region feedback and a tap follow the first track.
  int max_users = 1;
  // Who locks on the user in RECOGNIZE mode: the profile's SOM recognizers (thesis 5.2), or with
  // `lamstar_recognizer` its LAMSTAR detectors (thesis chapter 6: a profile trained with
  // `train --recognizer lamstar`; track/lamstar_recognizer.hpp). The TRACK mode is the SOM detector's and
  // tracker's either way. The constructor from parts leaves this to its caller (Tracker::set_recognizer).
  bool lamstar_recognizer = false;

  // Outputs, each off unless given. The poses file and the latency log must be two files.
  std::optional<output::UdpOutputConfig> udp;
  // Said once per packet kind on its first datagram not sent (output::UdpSender::set_warning).
  std::function<void(const std::string&)> udp_warning;
  // Poses on DDS as ROS 2 PoseStamped and TrackState (engine/output/dds_output.hpp); the config's user
  // is the session's user when left empty.
  std::optional<output::DdsOutputConfig> dds;
  std::optional<std::filesystem::path> poses;        // one CSV row per frame
  std::optional<std::filesystem::path> latency_log;  // per-frame latency records
  // How the latency log names the input (default: the source's own description).
  std::string source_name;
  // The cameras' timestamps are this host's CLOCK_REALTIME (Aravis's fake cameras): the latency log
  // then measures from the camera's timestamp.
  bool camera_clock_is_host = false;

  // Region-of-interest feedback (live cameras that take regions; the graph runner): >= 0 turns it on
  // with this margin in pixels around what the next frames need.
  int roi_margin = -1;

  // Prediction of the head's position (prediction/pose_predictor.hpp), when set: every frame's pose
  // carries the position predicted `ahead_s` after its camera time, and the opentrack packet sends it
  // instead of the smoothed one (the headtrack packet, the poses file and DDS keep the smoothed one).
  std::optional<prediction::PredictorConfig> predict;
  // A tap on the frames (frame_tap.hpp; the live view, engine/view), when set: made once the session is
  // built (it may read the session's rig, profile and tracker settings), fed every frame after the
  // outputs, and kept by the session until it is destroyed (a page may go on showing the last frame).
  std::function<std::shared_ptr<FrameTap>(Session&)> tap;

  // The runner: the flow graph (default) or every stage one after the other on this thread.
  bool serial = false;
  GraphOptions graph;       // run_mode follows the input (live for cameras)
  int64_t max_frames = -1;  // stop after this many frames (live: pairs read, dropped ones included)
};

// What a run did.
struct SessionResult {
  GraphStats run;           // frames, seconds, drops at the head (graph), latency records lost
  std::string runner;       // "serial runner" or "flow graph, N threads, M frames in flight[, live]"
  int64_t located = 0;      // frames with a face located (by any track)
  int64_t valid = 0;        // of those, with a 3D position
  int64_t tracking = 0;     // frames processed in TRACK mode
  int64_t first_lock = -1;  // the first frame located, -1 if none
  // Per user (Session::users(), in order): the user's name and the frames located on them.
  std::vector<std::pair<std::string, int64_t>> located_by_user;
  uint64_t latency_lost = 0;  // latency records the log could not take
  // UDP: datagrams sent and sends that failed, per packet (0 when not sent).
  uint64_t opentrack_sent = 0, opentrack_failed = 0, headtrack_sent = 0, headtrack_failed = 0;
  // Of the sends not made, those refused because nobody listened (ICMP port unreachable).
  uint64_t opentrack_refused = 0, headtrack_refused = 0;
  // The end report's UDP lines ("udp: opentrack packet to HOST:PORT: N sent, ...\n"), empty without UDP.
  std::string udp;
  // DDS: PoseStamped and TrackState samples written, writes that failed (0 when not published).
  uint64_t dds_poses_sent = 0, dds_states_sent = 0, dds_failed = 0;
  std::optional<capture::CaptureStats> capture;           // live cameras: every frame they delivered
  std::optional<capture::RegionRequests::Stats> regions;  // region feedback: the changes it asked for
  std::optional<io::PacedSource::Stats> paced;            // pace > 0: frames late against the recording
};

class Session {
 public:
  // Opens everything the description names: the input, the rig from its calibration, the profile and
  // background snapshot, the outputs' files and sockets. Throws io::InputError naming the file or the
  // setting when any of it is missing or wrong; std::invalid_argument for runner settings out of range.
  explicit Session(const SessionDescription& description);

  // From parts the caller owns and keeps alive (a preloaded recording, a rig and profile built once: the
  // benchmarks and tests). The description's input, calib, shading, profiles, user and pace are not used.
  Session(io::FrameSource& source, track::Rig& rig, const track::Profile& profile,
          std::optional<track::Background> background, const SessionDescription& description);
  // The same with several users (the user database), in the order a pose's `user` counts them.
  Session(io::FrameSource& source, track::Rig& rig, std::vector<const track::Profile*> users,
          std::optional<track::Background> background, const SessionDescription& description);

  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Runs the input to its end, max_frames, or request_stop(); on_pose (may be empty) sees every
  // frame's result in frame order, after the outputs. Closes the poses file and the latency log. Once.
  SessionResult run(const std::function<void(const FrameWork&)>& on_pose = {});

  // Ends run() soon, with every frame already read finished and written: live cameras stop reading, a
  // recording stops at the next frame. Any thread; async-signal-safe (atomic stores only).
  void request_stop();

  io::FrameSource& source() { return *source_; }
  capture::LiveSource* live() { return live_; }
  bool is_live() const { return live_ != nullptr; }
  track::Rig& rig() { return *rig_; }
  const track::Profile& profile() const { return *profile_; }  // the first user's
  const std::vector<const track::Profile*>& users() const { return users_; }
  track::Tracker& tracker() { return *tracker_; }
  const SessionDescription& description() const { return d_; }
  // The frames a run will go through: the input's length within max_frames; -1 for live cameras.
  int64_t expected_frames() const;

 private:
  class StoppableSource;
  void build(std::optional<track::Background> background);

  SessionDescription d_;
  // Owned when opened from the description, else borrowed.
  input::Input input_;
  std::optional<track::Rig> owned_rig_;
  std::vector<std::unique_ptr<track::Profile>> owned_profiles_;
  io::FrameSource* source_ = nullptr;
  capture::LiveSource* live_ = nullptr;
  io::PacedSource* paced_ = nullptr;  // pace > 0: the source, wrapping the input's
  track::Rig* rig_ = nullptr;
  const track::Profile* profile_ = nullptr;
  std::vector<const track::Profile*> users_;

  std::unique_ptr<StoppableSource> stoppable_;
  std::unique_ptr<track::Tracker> tracker_;
  std::optional<output::PoseOutput> udp_;
  std::optional<output::DdsPoseOutput> dds_;
  std::optional<LatencyLogWriter> latency_;
  std::optional<track::PoseCsvWriter> csv_;
  std::optional<RegionFeedback> regions_;
  std::optional<prediction::PosePredictor> predictor_;
  std::shared_ptr<FrameTap> tap_;
  std::atomic<bool> stop_{false};
  bool ran_ = false;
};

// The users `spec` names in `profiles`: one name, a list "a,b,c" (each once), or "all" (every folder of
// `profiles` with a profile.yml, by name). Throws io::InputError naming the spec or the folder.
std::vector<std::string> session_users(const std::filesystem::path& profiles, const std::string& spec);

// The names of a list "a,b,c" (or one name), by its syntax alone: throws std::invalid_argument saying
// which name is not one (empty, or characters outside letters, digits, '-', '_', '.') or is named twice.
// For the command line's check of --user (a usage error), before any folder is read.
std::vector<std::string> parse_user_list(const std::string& spec);

// The region planner for a rig: its rectification maps (raw <-> rectified pixels) and the tracker's
// disparity range; `lead_frames` frames ahead (those in flight).
capture::RoiPlanner make_roi_planner(const track::Rig& rig, const track::TrackerConfig& config,
                                     cv::Size frame, int margin, int lead_frames);

}  // namespace headtrack::engine::flow
