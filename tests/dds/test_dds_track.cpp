// `headtrack track --dds` read back with Cyclone DDS's C API over loopback (another process, the real
// network path): every pose of a replay arrives on rt/<topic> as a ROS 2 geometry_msgs/PoseStamped
// equal to the poses file, with the camera's timestamps and the rig's name; every frame's TrackState on
// rt/<topic>/state; and the serialized samples are the XCDR1 little-endian bytes a ROS 2 node decodes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "dds_test_support.hpp"
#include "engine/output/dds_output.hpp"
#include "headtrack_dds.h"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string q(const fs::path& p) {
  return quoted(p);
}

struct Stamped {
  int64_t ns = 0;
  std::string frame;
  double x = 0, y = 0, z = 0, qx = 0, qy = 0, qz = 0, qw = 0;
};

struct State {
  int64_t ns = 0;
  std::string frame, user;
  int64_t frame_id = 0;
  int mode = 0, side = 0;
  bool valid = false;
  float confidence = 0, edge = 0;
  double x = 0, y = 0, z = 0, rx = 0, ry = 0, rz = 0;
};

int64_t ns_of(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<int64_t>(t.sec) * 1'000'000'000 + t.nanosec;
}

// One run of track --dds into readers of this process, shared by the tests below.
class DdsTrackTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = use_loopback_dds();
    dir_ = new TempDir();
    const fs::path root = dir_->path();
    // The test recording: a sweep across the view with another person walking through and sensor noise.
    simulate_and_train(root, {{"train", "--trajectory training --frames 512 --seed 11"},
                              {"sweep", "--trajectory sweep-x --frames 90 --others 1 --seed 12"}});

    const std::string topic = "headtrack_test_" + std::to_string(::getpid()) + "/pose";
    DdsTestParticipant pp(domain_);
    const dds_entity_t poses = pp.reader(geometry_msgs_msg_dds__PoseStamped__desc, "rt/" + topic);
    const dds_entity_t poses_cdr = pp.reader(geometry_msgs_msg_dds__PoseStamped__desc, "rt/" + topic);
    const dds_entity_t states = pp.reader(headtrack_msgs_msg_dds__TrackState__desc, "rt/" + topic + "/state");
    const dds_entity_t states_cdr =
        pp.reader(headtrack_msgs_msg_dds__TrackState__desc, "rt/" + topic + "/state");
    // Reliable, and the replay waits until both readers of each topic are matched: nothing is lost.
    run_ = new CommandResult(run_command(q(headtrack_binary()) + " track --input " + q(root / "sweep") +
                                         " --user blob --profiles " + q(root / "profiles") +
                                         " --no-udp --poses " + q(root / "poses.csv") + " --dds /" + topic +
                                         " --dds-frame rig_a --dds-reliable --dds-wait 4"));
    ASSERT_EQ(run_->status, 0) << run_->output;
    poses_ = take_all<geometry_msgs_msg_dds__PoseStamped_, Stamped>(poses, [](const auto& m) {
      return Stamped{ns_of(m.header.stamp), m.header.frame_id,    m.pose.position.x,
                     m.pose.position.y,     m.pose.position.z,    m.pose.orientation.x,
                     m.pose.orientation.y,  m.pose.orientation.z, m.pose.orientation.w};
    });
    states_ = take_all<headtrack_msgs_msg_dds__TrackState_, State>(states, [](const auto& m) {
      return State{ns_of(m.header.stamp),
                   m.header.frame_id,
                   m.user,
                   m.frame_id,
                   m.mode,
                   m.side,
                   m.valid,
                   m.confidence,
                   m.edge_distance,
                   m.position.x,
                   m.position.y,
                   m.position.z,
                   m.raw_position.x,
                   m.raw_position.y,
                   m.raw_position.z};
    });
    poses_cdr_ = take_all_serialized(poses_cdr);
    states_cdr_ = take_all_serialized(states_cdr);
  }
  static void TearDownTestSuite() {
    delete run_;
    delete dir_;
  }
  // The recording's camera timestamps, by frame.
  static std::vector<int64_t> stamps() {
    auto src = io::open_source((dir_->path() / "sweep").string());
    std::vector<int64_t> out;
    cv::Mat l, r;
    io::FrameInfo info;
    while (src->read(l, r, info)) out.push_back(info.left_timestamp_ns);
    return out;
  }
  static inline uint32_t domain_ = 0;
  static inline TempDir* dir_ = nullptr;
  static inline CommandResult* run_ = nullptr;
  static inline std::vector<Stamped> poses_;
  static inline std::vector<State> states_;
  static inline std::vector<std::vector<uint8_t>> poses_cdr_, states_cdr_;
};

constexpr double kCsvMm = 0.005 + 1e-9;  // the poses file has positions to 0.01 mm

TEST_F(DdsTrackTest, EveryPoseOfTheReplayArrivesEqualToThePosesFile) {
  const auto rows = track::read_pose_csv(dir_->path() / "poses.csv");
  const auto t = stamps();
  ASSERT_EQ(rows.size(), t.size());
  std::vector<track::Pose> valid;
  for (const auto& p : rows)
    if (p.valid) valid.push_back(p);
  ASSERT_GT(valid.size(), rows.size() / 4) << "the tracker should hold a good part of this sweep";
  ASSERT_EQ(poses_.size(), valid.size()) << run_->output;
  EXPECT_THAT(run_->output, HasSubstr(std::to_string(valid.size()) + " poses on rt/headtrack_test_"));
  for (size_t i = 0; i < valid.size(); ++i) {
    const auto& p = valid[i];
    const auto& s = poses_[i];
    SCOPED_TRACE("frame " + std::to_string(p.frame_id));
    EXPECT_EQ(s.ns, t[static_cast<size_t>(p.frame_id)]);
    EXPECT_EQ(s.frame, "rig_a");
    EXPECT_NEAR(s.x * 1000, p.smoothed_mm.x, kCsvMm);
    EXPECT_NEAR(s.y * 1000, p.smoothed_mm.y, kCsvMm);
    EXPECT_NEAR(s.z * 1000, p.smoothed_mm.z, kCsvMm);
    EXPECT_EQ(s.qx, 0.0);
    EXPECT_EQ(s.qy, 0.0);
    EXPECT_EQ(s.qz, 0.0);
    EXPECT_EQ(s.qw, 1.0);
  }
}

TEST_F(DdsTrackTest, EveryFrameHasItsTrackStateEqualToThePosesFile) {
  const auto rows = track::read_pose_csv(dir_->path() / "poses.csv");
  const auto t = stamps();
  ASSERT_EQ(states_.size(), rows.size()) << run_->output;
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& p = rows[i];
    const auto& s = states_[i];
    SCOPED_TRACE("frame " + std::to_string(p.frame_id));
    EXPECT_EQ(s.frame_id, p.frame_id);
    EXPECT_EQ(s.ns, t[i]);
    EXPECT_EQ(s.frame, "rig_a");
    EXPECT_EQ(s.user, "blob");
    EXPECT_EQ(s.mode, p.mode == Mode::kTrack ? 2 : 1);
    EXPECT_EQ(s.side, p.side == Side::kLeft ? 1 : p.side == Side::kRight ? 2 : 0);
    EXPECT_EQ(s.valid, p.valid);
    EXPECT_NEAR(s.confidence, p.confidence, 0.0005 + 1e-4);
    EXPECT_EQ(s.edge < 0, !p.located);
    if (p.valid) {
      EXPECT_NEAR(s.x * 1000, p.smoothed_mm.x, kCsvMm);
      EXPECT_NEAR(s.rz * 1000, p.raw_mm.z, kCsvMm);
    }
    if (p.located) {
      // The face window's distance from the nearest edge of both images (disparity = left x - right x),
      // in face widths.
      double lx = p.centre.x, rx = p.centre.x;
      if (p.valid) (p.side == Side::kRight ? lx : rx) += p.side == Side::kRight ? p.disparity : -p.disparity;
      const double d = std::min({std::min(lx, rx) - p.window.width / 2.0, p.centre.y - p.window.height / 2.0,
                                 320 - (std::max(lx, rx) + p.window.width / 2.0),
                                 240 - (p.centre.y + p.window.height / 2.0)});
      EXPECT_NEAR(s.edge, std::max(0.0, d) / p.window.width,
                  0.012 / p.window.width + 1e-5);  // CSV: 0.01 px, disparity 0.001 px
    }
  }
}

TEST_F(DdsTrackTest, PoseStampedIsLittleEndianXcdr1AsRos2DecodesIt) {
  ASSERT_EQ(poses_cdr_.size(), poses_.size());
  ASSERT_FALSE(poses_.empty());
  for (size_t i = 0; i < poses_.size(); ++i) {
    CdrReader c(poses_cdr_[i]);
    EXPECT_EQ(c.encapsulation(), 0x0001) << "CDR_LE (XCDR1, little-endian)";
    const auto sec = c.get<int32_t>();
    const auto nanosec = c.get<uint32_t>();
    EXPECT_EQ(static_cast<int64_t>(sec) * 1'000'000'000 + nanosec, poses_[i].ns);
    EXPECT_LT(nanosec, 1'000'000'000U);
    EXPECT_EQ(c.string(), "rig_a");
    EXPECT_EQ(c.get<double>(), poses_[i].x);
    EXPECT_EQ(c.get<double>(), poses_[i].y);
    EXPECT_EQ(c.get<double>(), poses_[i].z);
    EXPECT_EQ(c.get<double>(), 0.0);
    EXPECT_EQ(c.get<double>(), 0.0);
    EXPECT_EQ(c.get<double>(), 0.0);
    EXPECT_EQ(c.get<double>(), 1.0);
    // 4 + 4 + 4 + "rig_a\0" = 18, aligned to 24 for the doubles, + 7 doubles: nothing else in the sample.
    EXPECT_EQ(c.position(), 80U);
    EXPECT_EQ(c.payload_size() - (c.options() & 3U), c.position());
  }
}

TEST_F(DdsTrackTest, TrackStateDecodesFieldByFieldInItsMessageOrder) {
  ASSERT_EQ(states_cdr_.size(), states_.size());
  for (size_t i = 0; i < states_.size(); ++i) {
    const State& s = states_[i];
    CdrReader c(states_cdr_[i]);
    EXPECT_EQ(c.encapsulation(), 0x0001);
    const auto sec = c.get<int32_t>();
    const auto nanosec = c.get<uint32_t>();
    EXPECT_EQ(static_cast<int64_t>(sec) * 1'000'000'000 + nanosec, s.ns);
    EXPECT_EQ(c.string(), "rig_a");
    EXPECT_EQ(c.get<int64_t>(), s.frame_id);
    EXPECT_EQ(c.get<uint8_t>(), s.mode);
    EXPECT_EQ(c.get<uint8_t>(), s.side);
    EXPECT_EQ(c.get<uint8_t>() != 0, s.valid);
    EXPECT_EQ(c.get<float>(), s.confidence);
    EXPECT_EQ(c.string(), "blob");
    for (const double v : {s.x, s.y, s.z, s.rx, s.ry, s.rz}) EXPECT_EQ(c.get<double>(), v);
    EXPECT_EQ(c.get<float>(), s.edge);
    EXPECT_EQ(c.payload_size() - (c.options() & 3U), c.position());
  }
}

TEST_F(DdsTrackTest, DefaultQosIsBestEffortKeepLastAsSensorStreamsAre) {
  const fs::path root = dir_->path();
  const std::string topic = "headtrack_qos_" + std::to_string(::getpid()) + "/pose";
  const std::string track = q(headtrack_binary()) + " track --input " + q(root / "sweep") +
                            " --user blob --profiles " + q(root / "profiles") +
                            " --no-udp --frames 30 --dds " + topic + " --dds-wait 1";
  {
    // A reliable reader does not match a best-effort writer: nobody to wait for.
    DdsTestParticipant pp(domain_);
    pp.reader(headtrack_msgs_msg_dds__TrackState__desc, "rt/" + topic + "/state", true);
    const auto r = run_command(track);
    EXPECT_NE(r.status, 0);
    EXPECT_THAT(r.output, HasSubstr("0 reader(s) on rt/" + topic + " and 0 on rt/" + topic + "/state"));
  }
  // A best-effort one matches, and what arrives (on loopback: every frame, but best effort promises
  // nothing) is the replay's frames in order.
  DdsTestParticipant pp(domain_);
  const dds_entity_t states =
      pp.reader(headtrack_msgs_msg_dds__TrackState__desc, "rt/" + topic + "/state", false);
  const auto r = run_command(track);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto got = take_all<headtrack_msgs_msg_dds__TrackState_, int64_t>(
      states, [](const auto& m) { return m.frame_id; });
  ASSERT_FALSE(got.empty());
  EXPECT_LE(got.size(), 30U);
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
}

TEST(DdsTopicNames, Ros2NamesGetTheRtPrefixAndBadNamesAreRefused) {
  EXPECT_EQ(engine::output::dds_topic_name("headtrack/pose"), "rt/headtrack/pose");
  EXPECT_EQ(engine::output::dds_topic_name("/rig_a/head"), "rt/rig_a/head");
  EXPECT_EQ(engine::output::dds_state_topic_name("/rig_a/head"), "rt/rig_a/head/state");
  for (const char* bad : {"", "/", "a//b", "a/", "1a", "a/2b", "a b", "a-b"})
    EXPECT_THROW(engine::output::dds_topic_name(bad), std::invalid_argument) << bad;
}

TEST(DdsTrackCli, BadTopicOrDomainIsRefusedNamingIt) {
  TempDir dir;
  const auto r = run_command(q(headtrack_binary()) + " track --input " + q(dir.path()) +
                             " --user u --profiles " + q(dir.path()) + " --dds 'a//b'");
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("--dds: 'a//b' is not a ROS 2 topic name"));
  const auto d = run_command("ROS_DOMAIN_ID=999 " + q(headtrack_binary()) + " track --input " +
                             q(dir.path()) + " --user u --profiles " + q(dir.path()) + " --dds");
  EXPECT_NE(d.status, 0);
  EXPECT_THAT(d.output, HasSubstr("ROS_DOMAIN_ID '999'"));
}

}  // namespace
}  // namespace headtrack::test
