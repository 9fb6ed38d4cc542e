// The user database (issue 17 item 1), end to end through the command line: three users trained from
// ORL faces of the shared data (tune split, stages/sim/face_sets.hpp) into one profiles folder; `track
// --user all` names the user in view in the poses file, in the end report and in the headtrack packet
// (received on a real socket), and names nobody for an untrained face; a list that leaves a user out
// does not name them either. Short recordings (128 training frames a user), so that it takes seconds.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "headtrack/packet.hpp"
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

// Trained: ORL subjects 11, 12, 13 (view 1); untrained: subject 14. All of the tune split.
constexpr int kUsers[] = {11, 12, 13};
constexpr int kUntrained = 14;

class UserDatabaseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = test::data_dir();
    if (!data_) return;
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    const std::string sim = q(test::headtrack_binary()) + " -q simulate --data " + q(*data_) +
                            " --background middlebury:tsukuba --noise 1 ";
    for (int s : kUsers) {
      const fs::path rec = root / ("train_s" + std::to_string(s));
      auto r = test::run_command(sim + "--out " + q(rec) + " --target orl:" + std::to_string(s) +
                                 "/1 --trajectory training --frames 128 --seed " + std::to_string(s));
      ASSERT_EQ(r.status, 0) << r.output;
      r = test::run_command(q(test::headtrack_binary()) + " -q train --input " + q(rec) +
                            " --frames 128 --user s" + std::to_string(s) + " --profiles " +
                            q(root / "profiles") + " --ellipse-left " + first_box(rec));
      ASSERT_EQ(r.status, 0) << r.output;
    }
    auto r = test::run_command(sim + "--out " + q(root / "empty") + " --target none --frames 16");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_command(q(test::headtrack_binary()) + " -q background --input " + q(root / "empty") +
                          " --profiles " + q(root / "profiles"));
    ASSERT_EQ(r.status, 0) << r.output;
    // A trained user (a later view: what they look like another day) and an untrained person, each
    // sweeping across the view.
    for (const auto& [name, subject] : {std::pair{"user_s12", 12}, std::pair{"untrained", kUntrained}}) {
      r = test::run_command(sim + "--out " + q(root / name) + " --target orl:" + std::to_string(subject) +
                            "/9 --trajectory sweep-x --frames 60 --seed 7");
      ASSERT_EQ(r.status, 0) << r.output;
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!data_) HEADTRACK_MISSING() << "needs ORL faces and Middlebury: " << test::data_dir_hint();
  }

  // The first frame's face box of the target, as --ellipse-left cx,cy,w,h.
  static std::string first_box(const fs::path& rec) {
    std::ifstream in(rec / "truth.csv");
    std::string line;
    while (std::getline(in, line) && (line.empty() || line[0] == '#' || line.rfind("frame", 0) == 0)) {
    }
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) c.push_back(f);
    const auto n = [&](size_t i) {
      return std::to_string(static_cast<int>(std::lround(std::stod(c.at(i)))));
    };
    return n(8) + "," + n(9) + "," + n(12) + "," + n(13);  // left_x, left_y, face_w, face_h
  }

  struct Run {
    test::CommandResult result;
    std::vector<track::Pose> poses;
    std::vector<std::string> names;  // the poses file's users
    std::vector<packet::Packet> packets;
  };
  static Run track(const std::string& recording, const std::string& users) {
    test::UdpSink headtrack;
    const fs::path poses = dir_->path() / (recording + "." + users + ".csv");
    Run run;
    run.result =
        test::run_command(q(test::headtrack_binary()) + " track --input " + q(dir_->path() / recording) +
                          " --user " + users + " --profiles " + q(dir_->path() / "profiles") + " --poses " +
                          q(poses) + " --udp 127.0.0.1:9 --udp-headtrack " + headtrack.endpoint());
    for (const auto& d : headtrack.finish()) run.packets.push_back(packet::decode(d.data(), d.size()));
    if (run.result.status == 0) run.poses = track::read_pose_csv(poses, nullptr, &run.names);
    return run;
  }

  static std::optional<fs::path> data_;
  static test::TempDir* dir_;
};
std::optional<fs::path> UserDatabaseTest::data_;
test::TempDir* UserDatabaseTest::dir_ = nullptr;

TEST_F(UserDatabaseTest, NamesTheTrainedUserInViewInThePosesTheReportAndThePacket) {
  const Run run = track("user_s12", "all");
  ASSERT_EQ(run.result.status, 0) << run.result.output;
  EXPECT_THAT(run.result.output, HasSubstr("users: frames located on each of the 3 users: s11 0, s12 "));
  int located = 0, named_right = 0;
  for (const auto& p : run.poses) {
    if (!p.located) continue;
    ++located;
    named_right += p.user >= 0 && run.names.at(static_cast<size_t>(p.user)) == "s12";
  }
  EXPECT_GT(located, 20) << "s12 is in view for most of the sweep";
  EXPECT_EQ(named_right, located) << "every located frame names s12";
  // The headtrack packet (version 2) of every frame: the user's index among all (s11 s12 s13) and name.
  ASSERT_EQ(run.packets.size(), run.poses.size());
  std::map<int64_t, const track::Pose*> by_frame;
  for (const auto& p : run.poses) by_frame[p.frame_id] = &p;
  for (const auto& pk : run.packets) {
    EXPECT_EQ(pk.version, 2);
    const track::Pose* p = by_frame.at(pk.frame_id);
    if (p->located) {
      EXPECT_EQ(pk.user, 1) << "frame " << pk.frame_id;
      EXPECT_EQ(pk.name(), "s12") << "frame " << pk.frame_id;
    } else {
      EXPECT_EQ(pk.user, -1) << "frame " << pk.frame_id;
      EXPECT_EQ(pk.name(), "") << "frame " << pk.frame_id;
    }
  }
}

TEST_F(UserDatabaseTest, AnUntrainedPersonIsNamedNobody) {
  const Run run = track("untrained", "all");
  ASSERT_EQ(run.result.status, 0) << run.result.output;
  for (const auto& p : run.poses) EXPECT_FALSE(p.located) << "frame " << p.frame_id << " named someone";
  EXPECT_THAT(run.result.output,
              HasSubstr("users: frames located on each of the 3 users: s11 0, s12 0, s13 0"));
  for (const auto& pk : run.packets) EXPECT_EQ(pk.user, -1);
}

// A list is the database: s12 left out of it is an untrained face to it.
TEST_F(UserDatabaseTest, AListNamesOnlyItsUsers) {
  const Run run = track("user_s12", "s11,s13");
  ASSERT_EQ(run.result.status, 0) << run.result.output;
  for (const auto& p : run.poses) EXPECT_FALSE(p.located) << "frame " << p.frame_id << " named someone";
  const Run one = track("user_s12", "s12,s11");
  ASSERT_EQ(one.result.status, 0) << one.result.output;
  int located = 0;
  for (const auto& p : one.poses) {
    located += p.located;
    if (p.located) {
      EXPECT_EQ(one.names.at(static_cast<size_t>(p.user)), "s12");
    }
  }
  EXPECT_GT(located, 20);
  for (const auto& pk : one.packets) {
    if (pk.user >= 0) {
      EXPECT_EQ(pk.user, 0) << "s12 is the list's first";
    }
  }
}

TEST_F(UserDatabaseTest, BadListsAreRefused) {
  // A list that is not one is a usage error (2); a user the folder does not hold, a run-time one (1).
  for (const auto& [users, says, status] :
       {std::tuple{"s11,,s12", "'' is not a user name", 2}, std::tuple{"s11,s11", "'s11' is named twice", 2},
        std::tuple{"s11,nobody", "nobody", 1}}) {
    const Run run = track("untrained", users);
    EXPECT_EQ(run.result.status, status) << users << ": " << run.result.output;
    EXPECT_THAT(run.result.output, HasSubstr(says)) << users;
  }
  test::TempDir empty;
  const auto r =
      test::run_command(q(test::headtrack_binary()) + " track --input " + q(dir_->path() / "untrained") +
                        " --user all --profiles " + q(empty.path()) + " --no-udp");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("holds no user's profile"));
}

}  // namespace
}  // namespace headtrack
