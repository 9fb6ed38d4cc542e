// Several rigs, one room: the room file, the fuser (stages/room) and `headtrack fuse` on two simulated
// rigs side by side whose views overlap, the user walking from one rig's view into the other's, both
// `track --dds` processes publishing over loopback DDS; the fused pose against the simulator's truth in
// the room frame.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "calib/synthetic_board.hpp"
#include "dds_test_support.hpp"
#include "eval/truth.hpp"
#include "headtrack_dds.h"
#include "io/frame_source.hpp"
#include "room/room.hpp"
#include "room/room_calibration.hpp"
#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

room::Room two_rigs(double b_x_mm) {
  room::Room r;
  r.rigs.push_back({"rig_a", "rig_a/pose", cv::Matx33d::eye(), {0, 0, 0}});
  r.rigs.push_back({"rig_b", "rig_b/pose", cv::Matx33d::eye(), {b_x_mm, 0, 0}});
  return r;
}

TEST(RoomFile, SavedRoomLoadsBackAndBadOnesAreRefusedNamingTheRig) {
  TempDir dir;
  room::Room r = two_rigs(350);
  const double c = std::cos(0.3), s = std::sin(0.3);
  r.rigs[1].R = cv::Matx33d(c, 0, s, 0, 1, 0, -s, 0, c);  // turned 0.3 rad about the vertical
  room::save_room(dir.path() / "room.yml", r);
  const room::Room back = room::load_room(dir.path() / "room.yml");
  ASSERT_EQ(back.rigs.size(), 2U);
  EXPECT_EQ(back.rigs[1].name, "rig_b");
  EXPECT_EQ(back.rigs[1].topic, "rig_b/pose");
  EXPECT_EQ(back.rigs[1].t_mm, cv::Vec3d(350, 0, 0));
  EXPECT_LT(cv::norm(back.rigs[1].R - r.rigs[1].R), 1e-12);
  EXPECT_LT(cv::norm(back.rigs[1].to_room({0, 0, 1000}) - cv::Vec3d(350 + 1000 * s, 0, 1000 * c)), 1e-9);

  auto refused = [&](const std::string& text, const std::string& why) {
    write(dir.path() / "bad.yml", "%YAML:1.0\n" + text);
    try {
      room::load_room(dir.path() / "bad.yml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const io::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("bad.yml"));
      EXPECT_THAT(e.what(), HasSubstr(why)) << text;
    }
  };
  refused("rigs: []\n", "no 'rigs' list");
  refused("rigs:\n  - { topic: a }\n", "rig 1: no name");
  refused("rigs:\n  - { name: a }\n", "rig 1 (a): no topic");
  refused("rigs:\n  - { name: a, topic: x }\n  - { name: a, topic: y }\n", "a second rig named a");
  refused("rigs:\n  - { name: a, topic: x }\n  - { name: b, topic: x }\n", "a second rig on topic x");
  refused("rigs:\n  - { name: a, topic: x, t_mm: [1, 2] }\n", "t_mm: must be a list of 3 numbers");
  refused("rigs:\n  - { name: a, topic: x, R: [1, 0, 0, 0, 1, 0, 0, 0, 2] }\n", "R is not a rotation");
  refused("rigs:\n  - { name: a, topic: x, R: [-1, 0, 0, 0, 1, 0, 0, 0, 1] }\n", "R is not a rotation");
  EXPECT_THROW(room::load_room(dir.path() / "none.yml"), io::InputError);
}

TEST(FuseCli, ABadRoomFileIsRefusedNamingIt) {
  TempDir dir;
  write(dir.path() / "room.yml", "%YAML:1.0\nrigs:\n  - { name: a, topic: 'x//y' }\n");
  const auto r = run_command(q(headtrack_binary()) + " fuse --room " + q(dir.path() / "room.yml"));
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("headtrack: error: "));
  EXPECT_THAT(r.output, HasSubstr("'x//y' is not a ROS 2 topic name"));
  const auto m = run_command(q(headtrack_binary()) + " fuse --room " + q(dir.path() / "none.yml"));
  EXPECT_NE(m.status, 0);
  EXPECT_THAT(m.output, HasSubstr("none.yml: no such room file"));
}

// Two rigs (the calibration of tests/calib's synthetic rig: its rectification turns the left camera) in
// one room, rig B 400 mm to the right of rig A and turned towards it; one board both left cameras see.
TEST(CalibrateRoom, PlacesTheSecondRigFromOneBoardBothSee) {
  TempDir dir;
  const SyntheticRig rig;
  const calib::Rectification rect = calib::rectify(rig.truth);
  const cv::Matx33d r1(rect.R1);
  cv::Matx33d rb_room;
  cv::Rodrigues(cv::Vec3d(0.02, -0.25, 0.03), rb_room);  // rig B -> room
  const cv::Vec3d tb_room(400, 12, -60);
  cv::Matx33d board_r;
  cv::Rodrigues(cv::Vec3d(0.15, -0.12, 0.05), board_r);  // board -> room (rig A's frame)
  const cv::Vec3d centre(rig.square * (rig.inner_corners.width - 1) / 2,
                         rig.square * (rig.inner_corners.height - 1) / 2, 0);
  const cv::Vec3d board_t = cv::Vec3d(180, 20, 850) - board_r * centre;
  // Each left camera's view: board -> rig (rectified) -> left camera (x_cam = R1^T x_rect).
  auto render = [&](const cv::Matx33d& r, const cv::Vec3d& t) {
    return rig.render(rig.truth.K1, rig.truth.D1, cv::Mat(r1.t() * r), cv::Mat(r1.t() * t));
  };
  cv::imwrite((dir.path() / "a.png").string(), render(board_r, board_t));
  cv::imwrite((dir.path() / "b.png").string(),
              render(rb_room.t() * board_r, rb_room.t() * (board_t - tb_room)));
  calib::save_calibration(rig.truth, dir.path() / "calib.yml");
  const std::string c = (dir.path() / "calib.yml").string();
  const auto r =
      run_command(q(headtrack_binary()) + " calibrate room --square 25 --out " + q(dir.path() / "room.yml") +
                  " --rig rig_a,rig_a/pose," + c + "," + (dir.path() / "a.png").string() +
                  " --rig rig_b,rig_b/pose," + c + "," + (dir.path() / "b.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const room::Room room = room::load_room(dir.path() / "room.yml");
  ASSERT_EQ(room.rigs.size(), 2U);
  EXPECT_EQ(room.rigs[0].t_mm, cv::Vec3d(0, 0, 0));
  EXPECT_LT(cv::norm(room.rigs[0].R - cv::Matx33d::eye()), 1e-12);
  EXPECT_EQ(room.rigs[1].topic, "rig_b/pose");
  EXPECT_LT(cv::norm(room.rigs[1].t_mm - tb_room), 4.0) << r.output;  // mm, from one board 0.85 m away
  EXPECT_LT(cv::norm(room.rigs[1].R - rb_room), 0.005) << r.output;   // about 0.3 degrees
  // A point in front of rig B lands where the truth puts it in the room.
  const cv::Vec3d p(-100, 30, 1500);
  EXPECT_LT(cv::norm(room.rigs[1].to_room(p) - (rb_room * p + tb_room)), 8.0);

  // A board that is not in the image is said so, naming the image.
  cv::imwrite((dir.path() / "blank.png").string(), cv::Mat(rig.image_size, CV_8UC1, cv::Scalar(128)));
  const auto bad =
      run_command(q(headtrack_binary()) + " calibrate room --square 25 --out " + q(dir.path() / "room2.yml") +
                  " --rig rig_a,rig_a/pose," + c + "," + (dir.path() / "a.png").string() +
                  " --rig rig_b,rig_b/pose," + c + "," + (dir.path() / "blank.png").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_THAT(bad.output, HasSubstr("blank.png: no 9x6 chessboard found (rig rig_b)"));
  EXPECT_FALSE(fs::exists(dir.path() / "room2.yml"));
}

// Two rigs seeing one walk along x with their own errors; rig A's view ends where rig B's has begun.
struct Walk {
  std::vector<room::RigSample> a, b;
  std::vector<cv::Vec3d> truth;
};
Walk synthetic_walk(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.3);
  Walk w;
  for (int k = 0; k < 200; ++k) {
    const cv::Vec3d t(-50 + 3.75 * k, 0, 1540);
    w.truth.push_back(t);
    room::RigSample a, b;
    a.stamp_ns = b.stamp_ns = k * 33'333'333LL;
    // A sees x < 400 (edge distance in face widths: 140 mm faces), B x > 250 (in its own frame: - 350).
    a.edge_distance = (400 - t[0]) / 140;
    b.edge_distance = (t[0] - 250) / 140;
    a.valid = a.edge_distance > 0;
    b.valid = b.edge_distance > 0;
    a.confidence = b.confidence = 3;
    a.position_mm = t + cv::Vec3d(2, -1, 4) + cv::Vec3d(noise(rng), noise(rng), noise(rng));
    b.position_mm =
        t - cv::Vec3d(350, 0, 0) + cv::Vec3d(-2, 1, -5) + cv::Vec3d(noise(rng), noise(rng), noise(rng));
    w.a.push_back(a);
    w.b.push_back(b);
  }
  return w;
}

// Both rigs' samples of each frame, frame after frame.
std::vector<room::FusedPose> fuse_in_step(room::Fuser& f, const Walk& w) {
  std::vector<room::FusedPose> out;
  for (size_t k = 0; k < w.truth.size(); ++k) {
    f.add(0, w.a[k]);
    f.add(1, w.b[k]);
    for (auto& p : f.take_ready()) out.push_back(p);
  }
  return out;
}

TEST(Fuser, TheSameFusedPosesWhateverOrderTheRigsSamplesArriveIn) {
  const uint64_t s = seed();
  const Walk w = synthetic_walk(s);
  auto run = [&](uint64_t order_seed) {
    room::Fuser f(two_rigs(350));
    std::mt19937_64 rng(order_seed);
    std::vector<room::FusedPose> out;
    size_t ia = 0, ib = 0;
    while (ia < w.a.size() || ib < w.b.size()) {
      const bool take_a = ib == w.b.size() || (ia < w.a.size() && rng() % 2 == 0);
      if (take_a)
        f.add(0, w.a[ia++]);
      else
        f.add(1, w.b[ib++]);
      for (auto& p : f.take_ready()) out.push_back(p);
    }
    for (auto& p : f.flush()) out.push_back(p);
    return out;
  };
  const auto x = run(s + 1), y = run(s + 2);
  ASSERT_EQ(x.size(), w.truth.size());
  ASSERT_EQ(y.size(), x.size());
  for (size_t k = 0; k < x.size(); ++k) {
    EXPECT_EQ(x[k].stamp_ns, w.a[k].stamp_ns);
    EXPECT_EQ(x[k].position_mm, y[k].position_mm) << "frame " << k;
  }
}

TEST(Fuser, HandOverFromOneRigToTheOtherDoesNotJump) {
  const Walk w = synthetic_walk(seed());
  room::Fuser f(two_rigs(350));
  const std::vector<room::FusedPose> out = fuse_in_step(f, w);
  ASSERT_EQ(out.size(), w.truth.size());
  double worst = 0;
  for (size_t k = 1; k < out.size(); ++k) {
    ASSERT_TRUE(out[k].valid);
    const cv::Vec3d jump = (out[k].position_mm - out[k - 1].position_mm) - (w.truth[k] - w.truth[k - 1]);
    worst = std::max(worst, cv::norm(jump));
  }
  // The rigs disagree by 10 mm; handed over at once, that is the jump. Blended over the overlap: < 1 mm
  // a frame beyond the noise.
  EXPECT_LT(worst, 2.5);
  EXPECT_EQ(out.front().weights[0], 1.0);
  EXPECT_EQ(out.back().weights[1], 1.0);
}

TEST(Fuser, ARigFarFromTheFusedPoseIsLeftOutWhileAnotherAgreesWithIt) {
  Walk w = synthetic_walk(seed());
  // Rig A's stereo goes wrong near its view's edge (depth 600 mm off) while still weighted.
  for (size_t k = 100; k < 110; ++k) w.a[k].position_mm[2] += 600;
  room::Fuser f(two_rigs(350));
  const std::vector<room::FusedPose> out = fuse_in_step(f, w);
  ASSERT_EQ(out.size(), w.truth.size());
  for (size_t k = 100; k < 110; ++k) {
    EXPECT_EQ(out[k].weights[0], 0.0) << k;
    EXPECT_LT(cv::norm(out[k].position_mm - w.truth[k]), 10.0) << k;
  }
  EXPECT_EQ(f.gated(), 10U);
}

TEST(Fuser, ARigThatStoppedIsNoLongerWaitedFor) {
  room::Fuser f(two_rigs(350));
  room::RigSample s;
  s.valid = true;
  s.edge_distance = 2;
  s.confidence = 1;
  s.position_mm = {10, 20, 1000};
  s.stamp_ns = 100;
  f.add(0, s);
  EXPECT_TRUE(f.take_ready().empty()) << "rig B may still send stamp 100";
  f.end(1);
  const auto out = f.take_ready();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].position_mm, cv::Vec3d(10, 20, 1000));
  s.stamp_ns = 50;
  f.add(0, s);
  EXPECT_EQ(f.out_of_order(), 1U);
}

// Two simulated rigs 350 mm apart along x, the user walking from x = -50 to 700 mm in the room at 1.54 m:
// rig A's stereo view ends near x = 400, rig B's begins near x = 250. Both rigs are tracked by their own
// `track --dds` processes; `headtrack fuse` fuses them. Shared by the tests below.
class FuseTwoRigsTest : public ::testing::Test {
 protected:
  static constexpr int kFrames = 200;
  static constexpr double kRigB = 350;
  static void SetUpTestSuite() {
    const uint32_t domain = use_loopback_dds();
    dir_ = new TempDir();
    const fs::path root = dir_->path();
    std::string a_csv = "frame,x_mm,y_mm,z_mm\n", b_csv = a_csv;
    for (int k = 0; k < kFrames; k += 10) {
      const double x = -50 + 750.0 * k / (kFrames - 10);
      a_csv += fmt::format("{},{},{},{}\n", k, x, -20, 1540);
      b_csv += fmt::format("{},{},{},{}\n", k, x - kRigB, -20, 1540);
    }
    write(root / "a.csv", a_csv);
    write(root / "b.csv", b_csv);
    const std::string h = q(headtrack_binary());
    simulate_and_train(
        root, {{"train", "--trajectory training --frames 512 --seed 31"},
               {"rig_a", "--trajectory csv:" + q(root / "a.csv") + " --frames 200 --others 1 --seed 32"},
               {"rig_b", "--trajectory csv:" + q(root / "b.csv") + " --frames 200 --others 1 --seed 33"}});
    const std::string tag = std::to_string(::getpid());
    room::Room room;
    room.rigs.push_back({"rig_a", "t" + tag + "/rig_a/pose", cv::Matx33d::eye(), {0, 0, 0}});
    room.rigs.push_back({"rig_b", "t" + tag + "/rig_b/pose", cv::Matx33d::eye(), {kRigB, 0, 0}});
    room::save_room(root / "room.yml", room);

    DdsTestParticipant pp(domain);
    const dds_entity_t fused = pp.reader(geometry_msgs_msg_dds__PoseStamped__desc, "rt/t" + tag + "/fused");
    auto track = [&](const std::string& name) {
      return h + " track --input " + q(root / name) + " --user blob --profiles " + q(root / "profiles") +
             " --no-udp --poses " + q(root / (name + ".csv")) + " --dds t" + tag + "/" + name +
             "/pose --dds-frame " + name + " --dds-reliable --dds-wait 1 > " + q(root / (name + ".log")) +
             " 2>&1";
    };
    // fuse first; each track waits for fuse's reader, fuse for this test's.
    const auto r =
        run_command(h + " fuse --room " + q(root / "room.yml") + " --dds t" + tag +
                    "/fused --dds-reliable --dds-wait 1 --idle 30 --poses " + q(root / "fused.csv") + " > " +
                    q(root / "fuse.log") + " 2>&1 & " + track("rig_a") + " & " + track("rig_b") + "; wait");
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* log : {"fuse.log", "rig_a.log", "rig_b.log"}) {
      std::ifstream in(root / log);
      logs_ += std::string(log) + ":\n" + std::string(std::istreambuf_iterator<char>(in), {}) + "\n";
    }
    published_ = take_all<geometry_msgs_msg_dds__PoseStamped_, cv::Vec3d>(fused, [](const auto& m) {
      return cv::Vec3d(m.pose.position.x, m.pose.position.y, m.pose.position.z) * 1000.0;
    });
  }
  static void TearDownTestSuite() { delete dir_; }

  struct Row {
    int64_t stamp = 0;
    bool valid = false;
    cv::Vec3d p;
    double wa = 0, wb = 0;
  };
  static std::vector<Row> fused_rows() {
    std::ifstream in(dir_->path() / "fused.csv");
    std::string line;
    std::getline(in, line);
    std::vector<Row> rows;
    while (std::getline(in, line)) {
      Row r;
      double x = 0, y = 0, z = 0, c = 0;
      int valid = 0;
      if (std::sscanf(line.c_str(), "%ld,%d,%lf,%lf,%lf,%lf,%lf,%lf", &r.stamp, &valid, &x, &y, &z, &c, &r.wa,
                      &r.wb) == 8) {
        r.valid = true;
        r.p = {x, y, z};
      } else {
        EXPECT_EQ(std::sscanf(line.c_str(), "%ld,%d,,,,,%lf,%lf", &r.stamp, &valid, &r.wa, &r.wb), 4) << line;
      }
      rows.push_back(r);
    }
    return rows;
  }
  static inline TempDir* dir_ = nullptr;
  static inline std::string logs_;
  static inline std::vector<cv::Vec3d> published_;
};

TEST_F(FuseTwoRigsTest, FusedPoseFollowsTheTruthAcrossTheHandOverWithoutAJump) {
  const fs::path root = dir_->path();
  const eval::Truth truth =
      eval::read_truth_csv(root / "rig_a" / "truth.csv");  // rig A's frame is the room's
  const auto rows = fused_rows();
  ASSERT_EQ(rows.size(), static_cast<size_t>(kFrames)) << logs_;
  ASSERT_EQ(published_.size(), static_cast<size_t>(std::count_if(rows.begin(), rows.end(),
                                                                 [](const Row& r) { return r.valid; })))
      << logs_;
  const auto a = track::read_pose_csv(root / "rig_a.csv");
  const auto b = track::read_pose_csv(root / "rig_b.csv");
  ASSERT_EQ(a.size(), rows.size());
  ASSERT_EQ(b.size(), rows.size());
  // Errors against the truth in the room: each rig alone, and fused.
  double err_a = 0, err_b = 0, err_f = 0;
  int n_a = 0, n_b = 0, n_f = 0;
  double worst_jump = 0, worst_jump_a = 0, worst_jump_b = 0;
  int64_t worst_at = -1;
  for (int k = 0; k < kFrames; ++k) {
    const auto* t = truth.target(k);
    ASSERT_NE(t, nullptr);
    const cv::Vec3d tr(t->position_mm.x, t->position_mm.y, t->position_mm.z);
    const auto& pa = a[static_cast<size_t>(k)];
    const auto& pb = b[static_cast<size_t>(k)];
    if (pa.valid)
      err_a += cv::norm(cv::Vec3d(pa.smoothed_mm.x, pa.smoothed_mm.y, pa.smoothed_mm.z) - tr), ++n_a;
    if (pb.valid)
      err_b += cv::norm(cv::Vec3d(pb.smoothed_mm.x + kRigB, pb.smoothed_mm.y, pb.smoothed_mm.z) - tr), ++n_b;
    if (rows[static_cast<size_t>(k)].valid) err_f += cv::norm(rows[static_cast<size_t>(k)].p - tr), ++n_f;
    if (k == 0) continue;
    const auto* t0 = truth.target(k - 1);
    const cv::Vec3d dt = tr - cv::Vec3d(t0->position_mm.x, t0->position_mm.y, t0->position_mm.z);
    const auto& f0 = rows[static_cast<size_t>(k - 1)];
    const auto& f1 = rows[static_cast<size_t>(k)];
    if (f0.valid && f1.valid) {
      const double j = cv::norm((f1.p - f0.p) - dt);
      if (j > worst_jump) worst_jump = j, worst_at = k;
    }
    const auto& a0 = a[static_cast<size_t>(k - 1)];
    if (a0.valid && pa.valid)
      worst_jump_a = std::max(worst_jump_a, cv::norm(cv::Vec3d(pa.smoothed_mm.x - a0.smoothed_mm.x,
                                                               pa.smoothed_mm.y - a0.smoothed_mm.y,
                                                               pa.smoothed_mm.z - a0.smoothed_mm.z) -
                                                     dt));
    const auto& b0 = b[static_cast<size_t>(k - 1)];
    if (b0.valid && pb.valid)
      worst_jump_b = std::max(worst_jump_b, cv::norm(cv::Vec3d(pb.smoothed_mm.x - b0.smoothed_mm.x,
                                                               pb.smoothed_mm.y - b0.smoothed_mm.y,
                                                               pb.smoothed_mm.z - b0.smoothed_mm.z) -
                                                     dt));
  }
  const std::string figures = fmt::format(
      "rig A: {} frames, mean error {:.1f} mm, worst jump {:.1f} mm; rig B: {} frames, {:.1f} mm, {:.1f} mm; "
      "fused: {} frames, {:.1f} mm, worst jump {:.1f} mm at frame {}",
      n_a, n_a ? err_a / n_a : 0, worst_jump_a, n_b, n_b ? err_b / n_b : 0, worst_jump_b, n_f,
      n_f ? err_f / n_f : 0, worst_jump, worst_at);
  std::printf("%s\n", figures.c_str());
  // The fused stream covers at least what the better rig covers, and the whole walk but its start.
  EXPECT_GE(n_f, std::max(n_a, n_b)) << figures;
  EXPECT_GE(n_f, n_a + n_b - 80) << figures << "\n" << logs_;
  // The hand-over does not jump: no frame-to-frame step beyond the truth's by 5 mm.
  EXPECT_LE(worst_jump, 5.0) << figures;
  // And it is at least as accurate as the better rig alone (within 1 mm of mean 3D error).
  EXPECT_LE(err_f / n_f, std::min(err_a / n_a, err_b / n_b) + 1.0) << figures;
  // Both rigs contributed, rig A at the start and rig B at the end.
  EXPECT_GT(rows[20].wa, 0.99) << figures;
  EXPECT_GT(rows[kFrames - 10].wb, 0.99) << figures;
}

}  // namespace
}  // namespace headtrack::test
