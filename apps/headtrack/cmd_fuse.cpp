// `headtrack fuse --room ROOM.yml`: several rigs, one room (thesis 7.2). Reads the TrackState topic of
// every rig the room file names (what their `track --dds TOPIC` publish), puts each pose in the room
// frame, fuses them by camera time (stages/room: each rig weighted by its confidence and by how far the
// face is from its view's edge, so the hand-over from one rig to the next is gradual) and publishes one
// pose on DDS, as track --dds does, with frame_id the room. Ends when every rig that published has
// stopped, after --frames fused poses, after --idle seconds without a sample, or on Ctrl-C.
#include <fmt/format.h>

#include <chrono>
#include <optional>

#include "cli.hpp"
#include "engine/output/dds_output.hpp"
#include "interrupt.hpp"
#include "io/atomic_file.hpp"
#include "room/room.hpp"

namespace headtrack::app {
namespace {

struct FuseArgs {
  std::string room, topic{engine::output::kDefaultDdsTopic}, frame = "room", user, poses;
  bool reliable = false;
  int64_t frames = -1;
  double idle = 0;  // 0: wait for the rigs however long
  double edge_ramp = 0.6;
  int wait = 0;
};

std::string csv_header(const room::Room& room) {
  std::string h = "stamp_ns,valid,x_mm,y_mm,z_mm,confidence";
  for (const auto& r : room.rigs) h += ",w_" + r.name;
  return h + "\n";
}

std::string csv_row(const room::FusedPose& f) {
  std::string s = fmt::format("{},{}", f.stamp_ns, f.valid ? 1 : 0);
  if (f.valid)
    s += fmt::format(",{:.3f},{:.3f},{:.3f},{:.3f}", f.position_mm[0], f.position_mm[1], f.position_mm[2],
                     f.confidence);
  else
    s += ",,,,";
  for (const double w : f.weights) s += fmt::format(",{:.4f}", w);
  return s + "\n";
}

void run_fuse(const FuseArgs& a) {
  const room::Room room = room::load_room(a.room);
  std::vector<std::string> topics;
  for (const auto& r : room.rigs) topics.push_back(r.topic);
  const auto reliability =
      a.reliable ? engine::output::DdsReliability::reliable : engine::output::DdsReliability::best_effort;
  engine::output::DdsOutputConfig out;
  out.topic = a.topic;
  out.frame_id = a.frame;
  out.user = a.user;
  out.reliability = reliability;
  out.wait_for_readers = a.wait;
  try {
    for (const auto& t : topics) (void)engine::output::dds_topic_name(t);
    (void)engine::output::dds_topic_name(out.topic);
    out.domain = engine::output::ros_domain_id();
  } catch (const std::invalid_argument& e) {
    throw Error(a.room + " or --dds: " + e.what());
  }
  engine::output::DdsStateReader reader(topics, reliability, out.domain);
  engine::output::DdsPoseOutput publisher(out);
  room::FuserOptions fo;
  fo.edge_ramp = a.edge_ramp;
  room::Fuser fuser(room, fo);

  std::string csv = csv_header(room);
  int64_t fused = 0, valid = 0;
  std::vector<uint64_t> samples(room.rigs.size(), 0), wrong_frame(room.rigs.size(), 0);
  std::vector<bool> seen(room.rigs.size(), false), ended(room.rigs.size(), false);
  uint64_t other_users = 0;
  auto publish = [&](const std::vector<room::FusedPose>& poses) {
    for (const auto& f : poses) {
      engine::output::HeadtrackPacket p;
      p.frame_id = fused;
      p.camera_ns = f.stamp_ns;
      p.mode = engine::output::packet_mode(f.valid ? engine::Mode::track : engine::Mode::recognize);
      p.valid = f.valid;
      p.confidence = static_cast<float>(f.confidence);
      p.raw_mm = p.smoothed_mm = {f.position_mm[0], f.position_mm[1], f.position_mm[2]};
      publisher.publish(p, -1);
      csv += csv_row(f);
      ++fused;
      valid += f.valid;
      if (a.frames >= 0 && fused >= a.frames) return;
    }
  };
  InterruptGuard guard;
  auto last_sample = std::chrono::steady_clock::now();
  bool any_sample = false;
  const int64_t tick_ns = 50'000'000;
  while (!InterruptGuard::interrupted() && (a.frames < 0 || fused < a.frames)) {
    // Which writers are gone, before taking: what they sent before going is taken below.
    const auto matched = reader.matched_writers();
    const int n = reader.wait(tick_ns, [&](size_t r, const engine::output::TrackState& s) {
      if (!a.user.empty() && s.user != a.user) {
        ++other_users;
        return;
      }
      if (s.frame_id != room.rigs[r].name) {
        ++wrong_frame[r];
        return;
      }
      ++samples[r];
      room::RigSample rs;
      rs.stamp_ns = s.camera_ns;
      rs.valid = s.valid;
      rs.confidence = s.confidence;
      rs.edge_distance = s.edge_distance;
      rs.position_mm = cv::Vec3d(s.position_m.x, s.position_m.y, s.position_m.z) * 1000.0;
      fuser.add(r, rs);
    });
    const auto now = std::chrono::steady_clock::now();
    if (n > 0) {
      last_sample = now;
      any_sample = true;
    }
    bool all_done = true;
    for (size_t r = 0; r < room.rigs.size(); ++r) {
      if (matched[r] > 0) seen[r] = true;
      if (seen[r] && matched[r] == 0 && !ended[r]) {
        ended[r] = true;
        fuser.end(r);
      }
      all_done = all_done && ended[r];
    }
    publish(fuser.take_ready());
    if (all_done) break;
    if (a.idle > 0 && std::chrono::duration<double>(now - last_sample).count() > a.idle && any_sample) break;
  }
  if (a.frames < 0 || fused < a.frames) publish(fuser.flush());
  if (!a.poses.empty()) io::write_file_atomically(a.poses, csv);
  for (size_t r = 0; r < room.rigs.size(); ++r)
    fmt::print("rig {}: {} samples on {}{}\n", room.rigs[r].name, samples[r],
               engine::output::dds_state_topic_name(room.rigs[r].topic),
               wrong_frame[r] > 0 ? fmt::format(" ({} with another frame_id, ignored)", wrong_frame[r]) : "");
  if (other_users > 0) fmt::print("{} samples of other users ignored\n", other_users);
  if (fuser.gated() > 0)
    fmt::print(
        "{} samples left out: farther than {:g} mm from the fused pose while another rig agreed with it\n",
        fuser.gated(), fo.gate_mm);
  if (fuser.out_of_order() > 0)
    fmt::print("{} samples older than their rig's last, ignored\n", fuser.out_of_order());
  fmt::print("fused {} poses, {} with a position, on {} (frame_id {}, {} writes failed)\n", fused, valid,
             engine::output::dds_topic_name(a.topic), a.frame, publisher.failed());
  if (!a.poses.empty()) fmt::print("poses: {}\n", a.poses);
}

void add_fuse_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "fuse",
      "Fuse the DDS poses of several rigs in one room into one pose (headtrack track --dds on each rig)");
  auto a = std::make_shared<FuseArgs>();
  cmd->add_option("--room", a->room,
                  "Room file (YAML): each rig's name (its --dds-frame), topic (its --dds) and placement "
                  "(t_mm, R: rig frame -> room)")
      ->required();
  cmd->add_option("--dds", a->topic, "ROS 2 topic of the fused pose (PoseStamped; TrackState on TOPIC/state)")
      ->capture_default_str();
  cmd->add_option("--dds-frame", a->frame, "header.frame_id of the fused pose: the room's name")
      ->capture_default_str();
  cmd->add_flag("--dds-reliable", a->reliable, "Reliable, keep-all QoS on every topic (default best effort)");
  cmd->add_option("--dds-wait", a->wait,
                  "Before the first fused pose, wait (up to 10 s) for this many readers of the fused pose "
                  "and state topics "
                  "(counted together)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--user", a->user, "Fuse only this user's poses (default: every sample)");
  cmd->add_option("--poses", a->poses,
                  "Also write the fused poses to this CSV file (stamp_ns, valid, x/y/z mm in the room, "
                  "confidence, each rig's weight)");
  cmd->add_option("--frames", a->frames, "Stop after this many fused poses")->check(CLI::PositiveNumber);
  cmd->add_option("--idle", a->idle, "Stop after this many seconds without a sample (default: never)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--edge-ramp", a->edge_ramp,
                  "A rig's weight rises from 0 at its view's edge to full this many face widths inside it")
      ->check(CLI::Range(0.01, 10.0))
      ->capture_default_str();
  cmd->callback([a] { run_fuse(*a); });
}

const CommandRegistration kFuseRegistration{72, add_fuse_command};

}  // namespace
}  // namespace headtrack::app
