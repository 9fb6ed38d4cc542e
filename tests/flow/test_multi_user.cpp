// Several users at once (issue 17 item 2, `track --max-users N`), end to end through the command line:
// two users trained from ORL faces of the shared data (tune split, stages/sim/face_sets.hpp) cross in
// front of each other with an untrained person in view. With --max-users 2 both are tracked (tracker
// performance against the simulator's truth, per user, through the same code as `headtrack eval`), no
// frame of one user's track sits on the other's face, the stranger is never named, and the poses file
// and the UDP packets (real receiving sockets) carry both users; the graph and the serial runner agree;
// --max-users 1 is the run without the flag; bad values are usage errors (exit 2). Short recordings (128
// training frames a user, 90 frames of crossing), so that it takes seconds.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <tuple>

#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "headtrack/packet.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "support/udp_sink.hpp"
#include "track/pose_csv.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

// s11 sweeps left to right in front (1.35 m), s12 right to left behind (1.65 m): they cross half-way,
// s12's face hidden behind s11's for a while; s14 (untrained) stands above them. Test views of the ORL
// subjects (8-10), trained on view 1.
constexpr const char* kCrossing = R"(frames: 90
seed: 5
background: {type: middlebury, name: tsukuba}
people:
  - name: s11
    type: orl
    subject: 11
    view: 9
    trajectory: {type: sweep, from: [-30, 40, 1350], to: [330, 40, 1350], period_s: 6}
  - name: s12
    type: orl
    subject: 12
    view: 9
    trajectory: {type: sweep, from: [380, 30, 1650], to: [-70, 30, 1650], period_s: 6}
  - name: stranger
    type: orl
    subject: 14
    view: 9
    trajectory: {type: static, at: [150, -220, 1600]}
sensor: {noise_sigma: 1}
)";

class MultiUserTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = test::data_dir();
    if (!data_) return;
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    const std::string sim = q(test::headtrack_binary()) + " -q simulate --data " + q(*data_) + " ";
    const std::string bg = "--background middlebury:tsukuba --noise 1 ";
    for (int s : {11, 12}) {
      const fs::path rec = root / ("train_s" + std::to_string(s));
      auto r = test::run_command(sim + bg + "--out " + q(rec) + " --target orl:" + std::to_string(s) +
                                 "/1 --trajectory training --frames 128 --seed " + std::to_string(s));
      ASSERT_EQ(r.status, 0) << r.output;
      r = test::run_command(q(test::headtrack_binary()) + " -q train --input " + q(rec) +
                            " --frames 128 --user s" + std::to_string(s) + " --profiles " +
                            q(root / "profiles") + " --ellipse-left " + sim::first_target_ellipse(rec));
      ASSERT_EQ(r.status, 0) << r.output;
    }
    auto r = test::run_command(sim + bg + "--out " + q(root / "empty") + " --target none --frames 16");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_command(q(test::headtrack_binary()) + " -q background --input " + q(root / "empty") +
                          " --profiles " + q(root / "profiles"));
    ASSERT_EQ(r.status, 0) << r.output;
    std::ofstream(root / "crossing.yml") << kCrossing;
    r = test::run_command(sim + "--scene " + q(root / "crossing.yml") + " --out " + q(root / "crossing"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!data_) HEADTRACK_MISSING() << "needs ORL faces and Middlebury: " << test::data_dir_hint();
  }

  struct Run {
    test::CommandResult result;
    fs::path poses;
    std::vector<packet::Packet> packets;
    std::vector<packet::OpentrackPose> opentrack;
  };
  static Run track(const std::string& name, const std::string& flags) {
    test::UdpSink opentrack, headtrack;
    Run run;
    run.poses = dir_->path() / (name + ".csv");
    run.result = test::run_command(
        q(test::headtrack_binary()) + " track --input " + q(dir_->path() / "crossing") + " --profiles " +
        q(dir_->path() / "profiles") + " --poses " + q(run.poses) + " --udp " + opentrack.endpoint() +
        " --udp-headtrack " + headtrack.endpoint() + " " + flags);
    for (const auto& d : headtrack.finish()) run.packets.push_back(packet::decode(d.data(), d.size()));
    for (const auto& d : opentrack.finish())
      run.opentrack.push_back(packet::decode_opentrack(d.data(), d.size()));
    return run;
  }
  static std::string file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }

  static std::optional<fs::path> data_;
  static test::TempDir* dir_;
};
std::optional<fs::path> MultiUserTest::data_;
test::TempDir* MultiUserTest::dir_ = nullptr;

TEST_F(MultiUserTest, TwoUsersCrossingAreBothTrackedAndNeverSwapped) {
  const Run run = track("two", "--user all --max-users 2");
  ASSERT_EQ(run.result.status, 0) << run.result.output;
  EXPECT_THAT(run.result.output, HasSubstr("users at once: up to 2 tracked"));
  EXPECT_THAT(run.result.output, HasSubstr("users: frames located on each of the 2 users: s11 "));

  // The poses file: two rows a frame, each user named in at most one of them.
  const fs::path root = dir_->path();
  const eval::Truth truth = eval::read_truth_csv(root / "crossing" / "truth.csv");
  const eval::PoseFile poses = eval::read_poses_for(run.poses, truth);
  EXPECT_EQ(poses.rows_per_frame, 2);
  EXPECT_EQ(poses.poses.size(), 2u * 90u);
  EXPECT_THAT(poses.users, ::testing::UnorderedElementsAre("s11", "s12"));

  // Each user against their own truth (the label maps): at least 95 % tracker performance, no frame on
  // the other user's face, none on the stranger's (person 3).
  eval::LabelMaps labels(root / "crossing" / "labels", cv::Size(truth.rig.width, truth.rig.height));
  const auto users = eval::evaluate_users(truth, poses, &labels);
  ASSERT_EQ(users.size(), 2u);
  for (const auto& u : users) {
    SCOPED_TRACE(u.user);
    ASSERT_TRUE(u.eval.tracker_performance.has_value());
    EXPECT_GE(*u.eval.tracker_performance, 0.95)
        << u.eval.correct_visible << " of " << u.eval.target_visible << " target-visible frames";
    EXPECT_EQ(u.swapped, 0) << "frames of " << u.user << "'s track on the other user's face";
    EXPECT_EQ(u.eval.wrong_face, 0) << "frames on another face (the stranger's included)";
    EXPECT_GT(u.eval.target_visible, 60) << "the scene shows both for most of its frames";
  }

  // The headtrack packets: one per track and frame, naming the same users as the rows, in row order.
  ASSERT_EQ(run.packets.size(), poses.poses.size());
  std::set<std::string> named;
  for (size_t i = 0; i < run.packets.size(); ++i) {
    const packet::Packet& pk = run.packets[i];
    const track::Pose& p = poses.poses[i];
    EXPECT_EQ(pk.frame_id, p.frame_id) << "packet " << i;
    EXPECT_EQ(pk.valid, p.valid) << "packet " << i;
    if (p.located) {
      const std::string user = poses.users.at(static_cast<size_t>(p.user));
      EXPECT_EQ(pk.name(), user) << "packet " << i;
      EXPECT_EQ(pk.user, user == "s11" ? 0 : 1) << "the index among --user all's users (sorted)";
      named.insert(user);
    } else {
      EXPECT_EQ(pk.user, -1) << "packet " << i;
    }
  }
  EXPECT_THAT(named, ::testing::UnorderedElementsAre("s11", "s12"));
  // The opentrack packet: the first track's, on its frames with a 3D position.
  size_t first_valid = 0;
  for (size_t i = 0; i < poses.poses.size(); i += 2) first_valid += poses.poses[i].valid;
  EXPECT_EQ(run.opentrack.size(), first_valid);

  // The graph and the serial runner: the same rows, bit for bit.
  const Run serial = track("two_serial", "--user all --max-users 2 --serial");
  ASSERT_EQ(serial.result.status, 0) << serial.result.output;
  EXPECT_EQ(file(serial.poses), file(run.poses));
}

TEST_F(MultiUserTest, OneUserAtATimeIsTheRunWithoutTheFlag) {
  const Run plain = track("plain", "--user s12,s11");
  const Run one = track("one", "--user s12,s11 --max-users 1");
  ASSERT_EQ(plain.result.status, 0) << plain.result.output;
  ASSERT_EQ(one.result.status, 0) << one.result.output;
  EXPECT_EQ(file(one.poses), file(plain.poses));
  EXPECT_EQ(plain.packets.size(), 90u) << "one headtrack packet a frame";
  ASSERT_EQ(one.packets.size(), plain.packets.size());
  for (size_t i = 0; i < one.packets.size(); ++i) {
    packet::Packet a = one.packets[i], b = plain.packets[i];
    a.send_ns = b.send_ns = 0;  // when it was sent
    EXPECT_EQ(a, b) << "packet " << i;
  }
  EXPECT_EQ(one.opentrack, plain.opentrack);
  EXPECT_THAT(one.result.output, ::testing::Not(HasSubstr("users at once")));
}

TEST_F(MultiUserTest, BadMaxUsersAreUsageErrors) {
  for (const auto& [flags, says] :
       {std::tuple{"--user all --max-users 0", "--max-users"},
        std::tuple{"--user all --max-users 3", "--max-users 3: more than the 2 users in"},
        std::tuple{"--user s11,s12 --max-users 3", "--max-users 3: more than the 2 users listed"},
        std::tuple{"--user s11 --max-users 2", "give them with --user all or a list"},
        std::tuple{"--user all --max-users 2 --recognizer lamstar", "LAMSTAR"}}) {
    const Run run = track("bad", flags);
    EXPECT_EQ(run.result.status, 2) << flags << ": " << run.result.output;
    EXPECT_THAT(run.result.output, HasSubstr(says)) << flags;
    EXPECT_TRUE(run.packets.empty()) << flags << ": nothing sent";
  }
}

}  // namespace
}  // namespace headtrack
