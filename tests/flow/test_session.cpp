// The tracking session (engine/flow/session.hpp): built from a description, it opens the input, the rig,
// the profile and background snapshot and the outputs, and its run gives the runners' poses bit for bit,
// writes the poses CSV and the latency log, sends the UDP packets, and stops early when asked. Bad
// descriptions are refused naming what is wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cstdio>

#include "engine/flow/session.hpp"
#include "eval/truth.hpp"
#include "io/frame_source.hpp"
#include "profiling/latency_log.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "support/udp_sink.hpp"
#include "track/pose_csv.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace headtrack::engine::flow {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

// How many of `datagrams` have `size` bytes.
int count_sized(const std::vector<std::vector<uint8_t>>& datagrams, size_t size) {
  int n = 0;
  for (const auto& d : datagrams) n += d.size() == size;
  return n;
}

class SessionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    const std::string face = sim::write_blob_face(root).string() + "@0,0,100,120";
    for (const auto& [name, args] : {std::pair{"train", "--trajectory training --frames 512 --seed 1"},
                                     std::pair{"sweep", "--trajectory sweep-x --frames 80 --seed 2"},
                                     std::pair{"sweep_z", "--trajectory sweep-z --frames 90 --seed 3"}}) {
      const auto r = test::run_command(q(test::headtrack_binary()) + " simulate --out " + q(root / name) +
                                       " --target image:" + face + " --noise 1 " + args);
      ASSERT_EQ(r.status, 0) << r.output;
    }
    auto train = io::open_source((root / "train").string());
    track::Rig rig = track::open_rig((root / "train").string(), train->size(), std::nullopt, std::nullopt);
    track::TrainOptions opt;
    opt.user = "blob";
    opt.left = track::parse_ellipse(sim::first_target_ellipse(root / "train"));
    track::save_profile(root / "profiles", track::train_user(*train, rig, opt));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static SessionDescription describe() {
    SessionDescription d;
    d.input = (dir_->path() / "sweep").string();
    d.profiles = dir_->path() / "profiles";
    d.user = "blob";
    return d;
  }
  static test::TempDir* dir_;
};
test::TempDir* SessionTest::dir_ = nullptr;

bool same_bits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

TEST_F(SessionTest, RunsTheRecordingIntoEveryOutputWithTheRunnersPoses) {
  test::UdpSink opentrack, headtrack;
  const fs::path out = dir_->path() / "outputs";
  fs::create_directories(out);
  SessionDescription d = describe();
  d.poses = out / "poses.csv";
  d.latency_log = out / "latency.csv";
  d.udp = output::UdpOutputConfig{{"127.0.0.1", opentrack.port()},
                                  output::Endpoint{"127.0.0.1", headtrack.port()}};
  std::vector<track::Pose> seen;
  Session session(d);
  EXPECT_FALSE(session.is_live());
  const SessionResult r = session.run([&](const FrameWork& w) { seen.push_back(w.pose); });
  ASSERT_EQ(r.run.frames, 80);
  ASSERT_EQ(seen.size(), 80u);
  EXPECT_GT(r.located, 60) << "the blob face is in view for most of the sweep";
  EXPECT_GE(r.first_lock, 0);
  EXPECT_THAT(r.runner, HasSubstr("flow graph"));
  EXPECT_EQ(r.headtrack_sent, 80u);
  EXPECT_EQ(r.opentrack_sent, static_cast<uint64_t>(r.valid))
      << "the opentrack packet only with a 3D position";
  EXPECT_EQ(count_sized(headtrack.finish(), output::kHeadtrackPacketSize), 80);
  EXPECT_EQ(count_sized(opentrack.finish(), output::kOpentrackPacketSize), r.valid);

  // The poses file holds what on_pose saw, and the latency log a record per frame.
  const auto rows = track::read_pose_csv(out / "poses.csv");
  ASSERT_EQ(rows.size(), seen.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].frame_id, seen[i].frame_id);
    EXPECT_EQ(rows[i].located, seen[i].located);
  }
  EXPECT_EQ(profiling::read_latency_log(out / "latency.csv").records.size(), 80u);

  // The same frames through the serial runner of a session built from parts give the same poses.
  auto source = io::open_source(d.input);
  track::Rig rig = track::open_rig(d.input, source->size(), std::nullopt, std::nullopt);
  const track::Profile profile = track::load_profile(d.profiles, d.user, rig.id);
  SessionDescription parts;
  parts.serial = true;
  Session serial(*source, rig, profile, track::load_background(d.profiles, source->size()), parts);
  std::vector<track::Pose> reference;
  const SessionResult sr = serial.run([&](const FrameWork& w) { reference.push_back(w.pose); });
  EXPECT_EQ(sr.runner, "serial runner");
  ASSERT_EQ(reference.size(), seen.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(reference[i].located, seen[i].located) << i;
    EXPECT_TRUE(same_bits(reference[i].smoothed_mm.z, seen[i].smoothed_mm.z)) << i;
    EXPECT_TRUE(same_bits(reference[i].centre.x, seen[i].centre.x)) << i;
  }
}

TEST_F(SessionTest, RequestStopEndsTheRunWithTheFramesReadFinished) {
  for (bool serial : {false, true}) {
    SCOPED_TRACE(serial ? "serial" : "graph");
    const fs::path poses = dir_->path() / (serial ? "stopped-serial.csv" : "stopped-graph.csv");
    SessionDescription d = describe();
    d.poses = poses;
    d.serial = serial;
    Session session(d);
    int64_t seen = 0;
    const SessionResult r = session.run([&](const FrameWork&) {
      if (++seen == 20) session.request_stop();  // as a signal handler would, from inside the run
    });
    EXPECT_GE(r.run.frames, 20);
    EXPECT_LE(r.run.frames, 20 + d.graph.tokens) << "only frames already admitted finish";
    EXPECT_EQ(track::read_pose_csv(poses).size(), static_cast<size_t>(r.run.frames))
        << "the poses file is complete for the frames that ran";
  }
}

TEST_F(SessionTest, MaxFramesStopsTheRun) {
  SessionDescription d = describe();
  d.max_frames = 25;
  Session session(d);
  EXPECT_EQ(session.run().run.frames, 25);
  EXPECT_THROW(session.run(), std::logic_error) << "a session runs once";
}

// Prediction (the description's `predict`): the tracking is untouched (the smoothed positions bit for
// bit), the opentrack packet carries the predicted position, and the predicted position is nearer the truth
// 40 ms later than the smoothed position is, on a sweep in depth (truth.csv's target between its frames,
// linearly; the run's constant head-point offset removed).
TEST_F(SessionTest, PredictionCarriesThePositionAheadAndLeavesTheTrackingAlone) {
  std::vector<track::Pose> plain, predicted;
  SessionDescription d = describe();
  d.input = (dir_->path() / "sweep_z").string();  // in view all along
  Session(d).run([&](const FrameWork& w) { plain.push_back(w.pose); });
  prediction::PredictorConfig pc;
  pc.ahead_s = 0.040;
  d.predict = pc;
  test::UdpSink opentrack;
  d.udp = output::UdpOutputConfig{{"127.0.0.1", opentrack.port()}, std::nullopt};
  Session(d).run([&](const FrameWork& w) { predicted.push_back(w.pose); });
  ASSERT_EQ(plain.size(), predicted.size());
  // The opentrack packet carries the predicted position (opentrack's convention: cm, y up).
  const auto datagrams = opentrack.finish();
  std::vector<const track::Pose*> sent;
  for (const track::Pose& p : predicted)
    if (p.valid) sent.push_back(&p);
  ASSERT_EQ(datagrams.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    const auto o = packet::decode_opentrack(datagrams[i].data(), datagrams[i].size());
    EXPECT_EQ(o.x_cm, sent[i]->predicted_mm.x / 10) << i;
    EXPECT_EQ(o.y_cm, -sent[i]->predicted_mm.y / 10) << i;
    EXPECT_EQ(o.z_cm, sent[i]->predicted_mm.z / 10) << i;
  }
  const eval::Truth truth = eval::read_truth_csv(dir_->path() / "sweep_z" / "truth.csv");
  auto truth_at = [&](double t) {
    const eval::TruthRow *before = nullptr, *after = nullptr;
    for (const auto& [frame, rows] : truth.frames) {
      const eval::TruthRow* r = truth.target(frame);
      if (r == nullptr) continue;
      if (r->time_s <= t) before = r;
      if (r->time_s >= t) {
        after = r;
        break;
      }
    }
    if (before == nullptr || after == nullptr) return std::optional<cv::Point3d>();
    const double a =
        after->time_s > before->time_s ? (t - before->time_s) / (after->time_s - before->time_s) : 0;
    return std::optional<cv::Point3d>(before->position_mm + a * (after->position_mm - before->position_mm));
  };
  cv::Point3d offset(0, 0, 0);
  int n = 0, with_prediction = 0;
  for (size_t i = 0; i < plain.size(); ++i) {
    EXPECT_TRUE(same_bits(plain[i].smoothed_mm.x, predicted[i].smoothed_mm.x)) << i;
    EXPECT_FALSE(plain[i].predicted) << i;
    if (!predicted[i].valid) continue;
    EXPECT_TRUE(predicted[i].predicted) << i;
    with_prediction += predicted[i].predicted;
    offset += predicted[i].smoothed_mm - truth.target(predicted[i].frame_id)->position_mm;
    ++n;
  }
  ASSERT_GT(n, 40) << "the tracker located too few frames of the sweep to measure";
  offset *= 1.0 / n;
  double e_smoothed = 0, e_predicted = 0;
  int m = 0;
  for (size_t i = 10; i < predicted.size(); ++i) {
    const track::Pose& p = predicted[i];
    if (!p.valid) continue;
    const auto later = truth_at(truth.target(p.frame_id)->time_s + 0.040);
    if (!later) continue;
    e_smoothed += cv::norm(p.smoothed_mm - offset - *later);
    e_predicted += cv::norm(p.predicted_mm - offset - *later);
    ++m;
  }
  ASSERT_GT(m, 30);
  std::printf("[prediction] 40 ms ahead on a depth sweep, %d frames: smoothed %.2f mm, predicted %.2f mm\n",
              m, e_smoothed / m, e_predicted / m);
  EXPECT_LT(e_predicted / m, 0.7 * e_smoothed / m)
      << "mean error against the truth 40 ms later: smoothed " << e_smoothed / m << " mm, predicted "
      << e_predicted / m << " mm over " << m << " frames";
}

TEST_F(SessionTest, PaceHandsTheRecordingOutAtItsRateWithTheSamePoses) {
  SessionDescription d = describe();
  d.max_frames = 40;
  Session fast(d);
  std::vector<track::Pose> reference;
  const SessionResult rf = fast.run([&](const FrameWork& w) { reference.push_back(w.pose); });
  EXPECT_FALSE(rf.paced) << "no pacing asked for";

  d.pace = 4;
  Session paced(d);
  std::vector<track::Pose> seen;
  const SessionResult r = paced.run([&](const FrameWork& w) { seen.push_back(w.pose); });
  ASSERT_TRUE(r.paced) << "the result says how the pacing went";
  EXPECT_EQ(r.paced->frames, r.run.frames);
  // No sooner than the recording's 40 frames take at 4 x (a lower bound only: a loaded machine is later).
  auto source = io::open_source(d.input);
  cv::Mat l, rr;
  io::FrameInfo first, last;
  ASSERT_TRUE(source->read(l, rr, first));
  for (int i = 1; i < 40; ++i) ASSERT_TRUE(source->read(l, rr, last));
  EXPECT_GE(r.run.seconds,
            static_cast<double>(last.left_timestamp_ns - first.left_timestamp_ns) / 4e9 * 0.99);
  ASSERT_EQ(seen.size(), reference.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].located, reference[i].located) << i;
    EXPECT_TRUE(same_bits(seen[i].smoothed_mm.z, reference[i].smoothed_mm.z)) << i;
  }
}

TEST_F(SessionTest, RefusesWhatItCannotBuildNamingIt) {
  SessionDescription d = describe();
  d.user = "nobody";
  EXPECT_THROW(Session{d}, io::InputError);
  d = describe();
  d.roi_margin = 16;
  try {
    Session s(d);
    ADD_FAILURE() << "regions of interest on a recording were accepted";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("regions of interest need two live cameras"));
  }
  d = describe();
  d.input = (dir_->path() / "no-such-recording").string();
  try {
    Session s(d);
    ADD_FAILURE() << "a missing input was accepted";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no-such-recording"));
  }
}

}  // namespace
}  // namespace headtrack::engine::flow
