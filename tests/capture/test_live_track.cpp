// Live tracking end to end, in a network namespace: a simulated recording is served at 200 fps by
// `headtrack fake-cameras`, `headtrack track --input aravis:127.0.0.1,127.0.0.2` tracks it with a
// profile trained here, and the test receives the UDP packets on a real socket and checks the poses
// against the recording's truth. The fake cameras send frame (t / period) mod N of the recording and
// stamp it with the start of its period, so a packet's camera timestamp names the recording frame.
// Every pair read is processed or dropped with its reason, and every camera frame is paired, dropped
// with its reason or still waiting: the counts add up. With --roi-margin, frames are read through a
// window while the face is held, the poses stay as close to the truth, and the full frame comes back
// when the face leaves (at the end of each loop of the recording); most changes of region are moves the
// cameras take while streaming, only the others restart them. With --roi-fps as well, the cameras
// run faster while a region is held (seen in the camera timestamps: the fake cameras stamp the start of
// each slot of the rate set, and a timestamp names recording frame timestamp / recording period
// whatever the rate), and at the full-frame rate again after the face is lost.
#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "engine/output/packets.hpp"
#include "live_test_util.hpp"
#include "profiling/latency_log.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/udp_sink.hpp"

namespace headtrack::capture {
namespace {

using namespace headtrack::capture::test;

constexpr int kFps = 200;
constexpr int64_t kPeriodNs = 1'000'000'000 / kFps;  // the recording's period: the full-frame rate's
constexpr int kRoiFps = 500;                         // the region rate of the --roi-fps run
constexpr int64_t kRoiPeriodNs = 1'000'000'000 / kRoiFps;
constexpr int kRecordingFrames = 140;
constexpr int kLiveFrames = 600;  // pairs read per run: 5 loops of the recording

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

// The numbers of `headtrack track`'s end report for a live run.
struct LiveReport {
  int64_t received_left = -1, received_right = -1, paired = -1, dropped = -1, waiting = -1;
  int64_t read = -1, processed = -1, dropped_at_head = -1;
  int64_t region_changes = -1, windowed_pairs = -1;
  int64_t region_moves = -1,
          restarts = -1;  // "capture: M region moves while streaming, R acquisition restarts"
  int64_t roi_changes = -1, roi_full_returns = -1, roi_moves = -1;
  std::map<double, int64_t> pairs_at_rate;  // "capture: at R fps (...): N pairs"
  int64_t rate_changes = -1, rate_unknown = -1;
  // "recognition apart from the frames (live): N recognitions, M frames out not located while one ran"
  int64_t recognitions = -1, pending = -1;
};

LiveReport parse_report(const std::string& out) {
  LiveReport r;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    long long a = 0, b = 0, c = 0, d = 0;
    if (std::sscanf(line.c_str(), "capture: received left %lld right %lld, paired %lld, dropped %lld", &a, &b,
                    &c, &d) == 4) {
      r.received_left = a;
      r.received_right = b;
      r.paired = c;
      r.dropped = d;
      const auto w = line.rfind("waiting ");
      if (w != std::string::npos) r.waiting = std::atoll(line.c_str() + w + 8);
    } else if (std::sscanf(line.c_str(), "graph: %lld pairs read, %lld processed, %lld dropped", &a, &b,
                           &c) == 3) {
      r.read = a;
      r.processed = b;
      r.dropped_at_head = c;
    } else if (std::sscanf(line.c_str(), "capture: %lld region changes, %lld pairs read through", &a, &b) ==
               2) {
      r.region_changes = a;
      r.windowed_pairs = b;
    } else if (std::sscanf(line.c_str(),
                           "capture: %lld region moves while streaming, %lld acquisition restarts", &a,
                           &b) == 2) {
      r.region_moves = a;
      r.restarts = b;
    } else if (double rate = 0; std::sscanf(line.c_str(), "capture: at %lf fps", &rate) == 1) {
      const auto colon = line.find("): ");
      if (colon != std::string::npos) r.pairs_at_rate[rate] = std::atoll(line.c_str() + colon + 3);
    } else if (std::sscanf(line.c_str(), "capture: %lld frame rate changes, %lld pairs read across", &a,
                           &b) == 2) {
      r.rate_changes = a;
      r.rate_unknown = b;
    } else if (std::sscanf(line.c_str(),
                           "regions of interest: %lld changes, %lld back to the full frame, %lld moves", &a,
                           &b, &c) == 3) {
      r.roi_changes = a;
      r.roi_full_returns = b;
      r.roi_moves = c;
    } else if (std::sscanf(line.c_str(),
                           "recognition apart from the frames (live): %lld recognitions, %lld frames out", &a,
                           &b) == 2) {
      r.recognitions = a;
      r.pending = b;
    }
  }
  return r;
}

// |pose - truth| in mm over the frames where the pose is valid and the target visible.
struct Errors {
  std::vector<double> mm;
  double median() const {
    if (mm.empty()) return 1e9;
    std::vector<double> v = mm;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }
};

class LiveTrack : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    netns_ = new Netns();
    dir_ = new headtrack::test::TempDir();
    if (!netns_->ok()) return;
    const fs::path& d = dir_->path();
    const std::string face =
        " --target image:" + headtrack::sim::write_blob_face(d).string() + "@0,0,100,120 --noise 1";
    const auto run = [](const std::string& cmd) {
      auto r = headtrack::test::run_command(cmd + " 2>&1");
      EXPECT_EQ(r.status, 0) << cmd << "\n" << r.output;
      return r;
    };
    run(bin() + " simulate --out " + q(d / "train") + face + " --trajectory training --frames 128 --seed 1");
    // The face moves across the view, then leaves both views (frames 91-139) until the loop starts
    // again: every loop of the fake cameras loses it. (With exit-x it left only the left view, and the
    // tracker could follow it in the right one and never let go.)
    {
      std::ofstream csv(d / "leave.csv");
      csv << "frame,x_mm,y_mm,z_mm\n0,150,0,1540\n90,350,0,1540\n91,3000,0,1540\n139,3000,0,1540\n";
    }
    run(bin() + " simulate --out " + q(d / "exit") + face + " --trajectory csv:" + q(d / "leave.csv") +
        " --frames " + std::to_string(kRecordingFrames) + " --fps " + std::to_string(kFps) + " --seed 3");
    run(bin() + " train --input " + q(d / "train") + " --user u --profiles " + q(d / "prof") +
        " --frames 128 --ellipse-left " + sim::first_target_ellipse(d / "train"));
    truth_ = new std::map<int64_t, sim::TruthRow>();
    for (const auto& row : sim::read_truth_csv(d / "exit" / "truth.csv"))
      if (row.person == 1) (*truth_)[row.frame] = row;
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete dir_;
    delete netns_;
    truth_ = nullptr;
    dir_ = nullptr;
    netns_ = nullptr;
  }
  void SetUp() override {
    if (!netns_->ok()) HEADTRACK_MISSING() << "live tracking needs a network namespace: " << netns_->error();
    ASSERT_EQ(truth_->size(), static_cast<size_t>(kRecordingFrames)) << "the set-up failed (see above)";
  }

  static std::string bin() { return q(headtrack::test::headtrack_binary()); }

  static void errors_of(int64_t recording_frame, const cv::Point3d& mm, Errors& e) {
    const auto& t = truth_->at(recording_frame);
    if (t.visible) e.mm.push_back(cv::norm(mm - cv::Point3d(t.position_mm)));
  }

  struct LiveRun {
    bool apart = false;  // run with --recognize-apart
    std::string output;
    LiveReport report;
    std::vector<engine::output::HeadtrackPacket> packets;
    profiling::LatencyLog latency;
  };

  // Serves the recording and tracks it live with `extra` arguments; `before_track` (if any) is called
  // with the test's receiving ports just before the track starts.
  static LiveRun track_live(const std::string& name, const std::string& extra,
                            const std::function<void(const std::vector<uint16_t>&)>& before_track = {}) {
    LiveRun out;
    const fs::path& d = dir_->path();
    Child cams({headtrack::test::headtrack_binary().string(), "fake-cameras", "--recording",
                (d / "exit").string(), "--fps", std::to_string(kFps)},
               d / (name + "-cameras.log"));
    EXPECT_TRUE(cams.wait_for("serving until interrupted", std::chrono::seconds(10))) << cams.output();
    headtrack::test::UdpSink opentrack, headtrack;
    EXPECT_TRUE(opentrack.ok() && headtrack.ok());
    const fs::path log = d / (name + "-latency.csv");
    if (before_track) before_track({opentrack.port(), headtrack.port()});
    const auto r = headtrack::test::run_command(
        bin() + " track --input aravis:127.0.0.1,127.0.0.2 --calib " + q(d / "exit" / "calib.yml") +
        " --user u --profiles " + q(d / "prof") + " --frames " + std::to_string(kLiveFrames) + " --udp " +
        opentrack.endpoint() + " --udp-headtrack " + headtrack.endpoint() + " --latency-log " + q(log) +
        " --camera-clock realtime " + extra + " 2>&1");
    out.output = r.output;
    out.apart = extra.find("--recognize-apart") != std::string::npos;
    EXPECT_EQ(r.status, 0) << r.output;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last datagrams
    for (const auto& bytes : headtrack.finish())
      out.packets.push_back(engine::output::decode_headtrack(bytes));
    out.report = parse_report(r.output);
    if (r.status == 0) out.latency = profiling::read_latency_log(log);
    return out;
  }

  // With regions: most changes keep the sizes and are moves the cameras take while streaming; only the
  // others (a new size, the full frame and back) restart them, each camera once per change.
  static void check_moves(const LiveRun& run) {
    const LiveReport& rep = run.report;
    std::printf(
        "regions: %lld changes (%lld moves, %lld back to the full frame); cameras: %lld region changes, "
        "%lld moves while streaming, %lld acquisition restarts\n",
        static_cast<long long>(rep.roi_changes), static_cast<long long>(rep.roi_moves),
        static_cast<long long>(rep.roi_full_returns), static_cast<long long>(rep.region_changes),
        static_cast<long long>(rep.region_moves), static_cast<long long>(rep.restarts));
    EXPECT_GT(rep.roi_moves, 0) << run.output;
    EXPECT_GT(rep.region_moves, 0) << "no region moved while the cameras streamed\n" << run.output;
    EXPECT_LE(rep.region_moves, 2 * rep.roi_moves) << run.output;
    EXPECT_LE(rep.restarts, 2 * (rep.roi_changes - rep.roi_moves)) << run.output;
    EXPECT_LE(rep.region_moves, rep.region_changes) << run.output;
  }

  // The checks every run shares; returns the errors against truth of the valid poses. `region_period_ns`:
  // the cameras' period while a region is held (kPeriodNs without --roi-fps).
  static Errors check_run(const LiveRun& run, int64_t region_period_ns = kPeriodNs) {
    const LiveReport& rep = run.report;
    // Every camera frame: paired, dropped with a reason, or waiting for its partner at the end.
    EXPECT_GT(rep.paired, 0) << run.output;
    EXPECT_EQ(rep.received_left + rep.received_right, 2 * rep.paired + rep.dropped + rep.waiting)
        << run.output;
    // Every pair read: processed or dropped at the head with its reason; --frames counts pairs read.
    EXPECT_EQ(rep.read, kLiveFrames) << run.output;
    EXPECT_EQ(rep.read, rep.paired) << run.output;
    EXPECT_EQ(rep.processed + rep.dropped_at_head, rep.read) << run.output;
    EXPECT_EQ(static_cast<int64_t>(run.packets.size()), rep.processed) << "one packet per processed frame";
    // The latency log holds every pair read, the dropped ones with their reason, on the host clock.
    EXPECT_EQ(static_cast<int64_t>(run.latency.records.size()), rep.read);
    EXPECT_TRUE(run.latency.camera_clock_is_host);
    int64_t dropped_rows = 0, pending_rows = 0;
    for (const auto& rec : run.latency.records) {
      if (rec.drop != engine::DropReason::none) {
        ++dropped_rows;
        EXPECT_EQ(rec.drop, engine::DropReason::no_token);
      }
      pending_rows += rec.mode == engine::Mode::pending;
    }
    EXPECT_EQ(dropped_rows, rep.dropped_at_head);
    // With --recognize-apart, recognition runs beside the frames: the first frame at least started one,
    // and the frames out while one ran are the log's pending rows; without it, none is pending.
    if (run.apart) {
      EXPECT_GE(rep.recognitions, 1) << run.output;
      EXPECT_EQ(rep.pending, pending_rows) << run.output;
    } else {
      EXPECT_EQ(rep.recognitions, -1) << "no recognition apart without the flag\n" << run.output;
      EXPECT_EQ(pending_rows, 0) << run.output;
    }

    Errors e;
    int64_t last_id = -1;
    for (const auto& p : run.packets) {
      EXPECT_GT(p.frame_id, last_id) << "packets in frame order";
      last_id = p.frame_id;
      // The camera timestamp is the start of its slot (of the rate the cameras ran at), and names the
      // recording frame of that moment: timestamp / recording period.
      EXPECT_TRUE(p.camera_ns % kPeriodNs == 0 || p.camera_ns % region_period_ns == 0)
          << "frame " << p.frame_id;
      const int64_t frame = (p.camera_ns / kPeriodNs) % kRecordingFrames;
      if (p.valid) errors_of(frame, {p.raw_mm.x, p.raw_mm.y, p.raw_mm.z}, e);
    }
    return e;
  }

  static Netns* netns_;
  static headtrack::test::TempDir* dir_;
  static std::map<int64_t, sim::TruthRow>* truth_;
};

Netns* LiveTrack::netns_ = nullptr;
headtrack::test::TempDir* LiveTrack::dir_ = nullptr;
std::map<int64_t, sim::TruthRow>* LiveTrack::truth_ = nullptr;

TEST_F(LiveTrack, TracksServedCamerasAgainstTruthWithAndWithoutRegionsOfInterest) {
  // The same recording tracked from its folder (every frame, in order): the reference accuracy.
  const fs::path& d = dir_->path();
  const auto replay =
      headtrack::test::run_command(bin() + " track --input " + q(d / "exit") + " --user u --profiles " +
                                   q(d / "prof") + " --no-udp --poses " + q(d / "replay.csv") + " 2>&1");
  ASSERT_EQ(replay.status, 0) << replay.output;
  Errors reference;
  {
    std::ifstream in(d / "replay.csv");
    std::string line;
    std::getline(in, line);  // header: frame_id,mode,side,located,valid,x,y,z,raw_x,raw_y,raw_z,...
    while (std::getline(in, line)) {
      long long id = 0;
      char mode[16] = {}, side[16] = {};
      int located = 0, valid = 0;
      double x, y, z, rx, ry, rz;
      if (std::sscanf(line.c_str(), "%lld,%15[^,],%15[^,],%d,%d,%lf,%lf,%lf,%lf,%lf,%lf", &id, mode, side,
                      &located, &valid, &x, &y, &z, &rx, &ry, &rz) == 11 &&
          valid)
        errors_of(id, {rx, ry, rz}, reference);
    }
  }
  ASSERT_GT(reference.mm.size(), 20u) << replay.output;

  // The full frame with recognition beside the frames (--recognize-apart), the regions without.
  const LiveRun full = track_live("full", "--recognize-apart");
  const Errors full_e = check_run(full);
  EXPECT_EQ(full.report.region_changes, 0);
  EXPECT_EQ(full.report.windowed_pairs, 0);
  EXPECT_EQ(full.report.restarts, 0);

  const LiveRun roi = track_live("roi", "--roi-margin 16");
  const Errors roi_e = check_run(roi);
  // Windows while the face is held, the full frame again after it leaves (once per loop at least).
  EXPECT_GT(roi.report.windowed_pairs, 0) << roi.output;
  EXPECT_LT(roi.report.windowed_pairs, roi.report.paired) << roi.output;
  // The full frame comes back whenever the tracker loses the face (it leaves both views at the end of
  // each loop); the return itself is also checked in test_capture_live
  // (RegionFeedbackWindowsBothCamerasAndReturnsToTheFullFrame).
  long long processed = 0, located = 0;
  const auto at = roi.output.find("frames in ");
  const auto lo = roi.output.find("face located in ");
  if (at != std::string::npos && lo != std::string::npos) {
    processed = std::atoll(roi.output.c_str() + roi.output.rfind('\n', at) + 1);
    located = std::atoll(roi.output.c_str() + lo + 16);
  }
  if (located < processed) {
    EXPECT_GE(roi.report.roi_full_returns, 1) << "the face was lost but the cameras kept their regions\n"
                                              << roi.output;
  } else {
    std::printf("note: the tracker held the face in all %lld frames (no return to the full frame to check)\n",
                processed);
  }
  EXPECT_GT(roi.report.region_changes, 0) << roi.output;
  check_moves(roi);

  std::printf(
      "median |pose - truth|: replay %.1f mm (%zu poses), live %.1f mm (%zu), live with regions %.1f mm "
      "(%zu)\n",
      reference.median(), reference.mm.size(), full_e.median(), full_e.mm.size(), roi_e.median(),
      roi_e.mm.size());
  // Poses live, with or without regions, as close to the truth as the replay's (a frame dropped here
  // and there changes the tracker's history, so not bit for bit). On a loaded 2-core machine most pairs
  // can be dropped at the head (counted, checked above: 494 of 600 once, with builds running beside it),
  // so the floor is what a median needs, not a throughput.
  EXPECT_GT(full_e.mm.size(), 20u) << full.output;
  EXPECT_GT(roi_e.mm.size(), 20u) << roi.output;
  EXPECT_LE(full_e.median(), reference.median() + 5.0);
  EXPECT_LE(roi_e.median(), reference.median() + 5.0);

  // Regions and a region rate: full frame 200 fps, 500 fps while a region is held.
  const LiveRun fast = track_live("roi-fps", "--roi-margin 16 --roi-fps " + std::to_string(kRoiFps));
  const Errors fast_e = check_run(fast, kRoiPeriodNs);
  const LiveReport& rep = fast.report;
  EXPECT_GT(rep.windowed_pairs, 0) << fast.output;
  check_moves(fast);
  EXPECT_THAT(fast.output, ::testing::HasSubstr("capture: frame rate 500 fps asked (region rate 500 fps"));
  // The rate each processed frame was read at, from its camera timestamp: on the 2 ms grid only -> 500
  // fps, on the 5 ms grid only -> 200 fps (on both, every 10 ms: either).
  int64_t at_region_rate = 0, at_full_rate = 0, full_after_region = 0;
  for (const auto& p : fast.packets) {
    const bool on2 = p.camera_ns % kRoiPeriodNs == 0, on5 = p.camera_ns % kPeriodNs == 0;
    if (on2 && !on5) ++at_region_rate;
    if (on5 && !on2) {
      ++at_full_rate;
      if (at_region_rate > 0) ++full_after_region;
    }
  }
  std::printf("--roi-fps %d: %lld frames processed read at 500 fps, %lld at 200 fps (%lld after a region)\n",
              kRoiFps, static_cast<long long>(at_region_rate), static_cast<long long>(at_full_rate),
              static_cast<long long>(full_after_region));
  EXPECT_GT(at_region_rate, 0) << "the cameras never ran faster while a region was held\n" << fast.output;
  // The end report's pairs per rate: every pair read counted once, and no more frames read at a rate
  // than the timestamps show.
  ASSERT_EQ(rep.pairs_at_rate.count(kFps), 1u) << fast.output;
  ASSERT_EQ(rep.pairs_at_rate.count(kRoiFps), 1u) << fast.output;
  EXPECT_EQ(rep.pairs_at_rate.at(kFps) + rep.pairs_at_rate.at(kRoiFps) + rep.rate_unknown, rep.paired)
      << fast.output;
  EXPECT_LE(at_region_rate, rep.pairs_at_rate.at(kRoiFps) + rep.rate_unknown) << fast.output;
  EXPECT_LE(at_full_rate, rep.pairs_at_rate.at(kFps) + rep.rate_unknown) << fast.output;
  EXPECT_GE(rep.rate_changes, 1) << fast.output;
  // After a loss of lock (600 pairs span at least 1.2 s of the recording, in which the face leaves
  // both views at least twice), the full frame and its rate again.
  EXPECT_GE(rep.roi_full_returns, 1) << fast.output;
  EXPECT_GE(rep.rate_changes, 2) << fast.output;
  EXPECT_GT(full_after_region, 0) << "the full-frame rate never came back after a region\n" << fast.output;
  std::printf("live with regions at %d fps: median |pose - truth| %.1f mm (%zu)\n", kRoiFps, fast_e.median(),
              fast_e.mm.size());
  EXPECT_GT(fast_e.mm.size(), 20u) << fast.output;
  EXPECT_LE(fast_e.median(), reference.median() + 5.0);
}

// A hostile neighbour (issue 14): while `track` runs, seeded random and mutated GVSP and GVCP packets go
// from addresses that are not the cameras' (127.0.0.3, 127.0.0.4) to every UDP port open in the namespace
// (the track's stream and control sockets among them; not the cameras' GVCP port 3956 or the test's
// receivers). The run ends as any other: no crash, no hang, every frame accounted for, the poses as
// close to the truth, and both cameras' stream guards count what they refused.
class Attacker {
 public:
  Attacker(uint64_t seed, std::vector<uint16_t> spared) : spared_(std::move(spared)), rng_(seed) {
    thread_ = std::thread([this] { run(); });
  }
  ~Attacker() { stop(); }
  int64_t stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
    return sent_;
  }

 private:
  // The local UDP ports open in this thread's namespace (/proc/thread-self/net/udp), but the spared.
  std::vector<uint16_t> targets() const {
    std::vector<uint16_t> ports;
    std::ifstream in("/proc/thread-self/net/udp");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      unsigned ip = 0, port = 0;
      if (std::sscanf(line.c_str(), " %*d: %8X:%4X", &ip, &port) != 2) continue;
      if (port == 3956 || std::find(spared_.begin(), spared_.end(), port) != spared_.end()) continue;
      if (std::find(ports.begin(), ports.end(), port) == ports.end())
        ports.push_back(static_cast<uint16_t>(port));
    }
    return ports;
  }
  std::vector<uint8_t> packet() {
    std::uniform_int_distribution<int> byte(0, 255), kind(0, 9);
    auto random_bytes = [&](size_t n) {
      std::vector<uint8_t> b(n);
      for (auto& v : b) v = static_cast<uint8_t>(byte(rng_));
      return b;
    };
    const int k = kind(rng_);
    if (k < 5) {  // GVSP: a leader, payload or trailer (or other content), mutated
      std::vector<uint8_t> p = random_bytes(8 + static_cast<size_t>(byte(rng_)) * 6);
      p[0] = p[1] = 0;
      const int format = std::uniform_int_distribution<int>(0, 8)(rng_);
      p[4] = static_cast<uint8_t>(format | (byte(rng_) < 64 ? 0x80 : 0));
      if (byte(rng_) < 192) {  // a packet id a frame could have
        p[5] = p[6] = 0;
        p[7] = static_cast<uint8_t>(byte(rng_) % 64);
      }
      if (format == 1 && p.size() > 12) {
        p[10] = 0;
        p[11] = static_cast<uint8_t>(byte(rng_) < 128 ? 1 : byte(rng_));  // payload type image, or not
      }
      return p;
    }
    if (k < 8) {  // GVCP: an acknowledgement (a pending ack with a long timeout among them)
      std::vector<uint8_t> p = random_bytes(8 + static_cast<size_t>(byte(rng_) % 64));
      static constexpr uint8_t kAcks[] = {0x81, 0x83, 0x85, 0x87, 0x89, 0x99};
      p[0] = 0;
      p[1] = 0;
      p[2] = 0;
      p[3] = kAcks[static_cast<size_t>(byte(rng_)) % 6];
      return p;
    }
    return random_bytes(1 + static_cast<size_t>(byte(rng_)) * 8);
  }
  void run() {
    int from[2] = {::socket(AF_INET, SOCK_DGRAM, 0), ::socket(AF_INET, SOCK_DGRAM, 0)};
    const char* addresses[2] = {"127.0.0.3", "127.0.0.4"};
    for (int i = 0; i < 2; ++i) {
      sockaddr_in a{};
      a.sin_family = AF_INET;
      inet_pton(AF_INET, addresses[i], &a.sin_addr);
      EXPECT_EQ(::bind(from[i], reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << addresses[i];
    }
    std::vector<uint16_t> ports;
    auto rescan = std::chrono::steady_clock::now();
    while (!done_) {
      if (std::chrono::steady_clock::now() >= rescan) {  // the track's sockets come and go
        ports = targets();
        rescan = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
      }
      for (uint16_t port : ports) {
        const auto p = packet();
        sockaddr_in to{};
        to.sin_family = AF_INET;
        to.sin_port = htons(port);
        to.sin_addr.s_addr = htonl(std::uniform_int_distribution<int>(0, 1)(rng_) ? 0x7f000001 : 0x7f000002);
        if (::sendto(from[sent_ % 2], p.data(), p.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to) > 0)
          ++sent_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));  // a few thousand a second
    }
    for (int fd : from) ::close(fd);
  }

  std::vector<uint16_t> spared_;
  std::mt19937_64 rng_;
  std::atomic<bool> done_{false};
  int64_t sent_ = 0;
  std::thread thread_;
};

TEST_F(LiveTrack, HostilePacketsNeitherCrashItNorReachAFrame) {
  const uint64_t seed = headtrack::test::seed();
  // The test's UDP receivers are made in track_live: spare every port open now and theirs (the
  // Attacker rescans; ports it finds later are the track's and the cameras').
  std::vector<uint16_t> spared;
  {
    std::ifstream in("/proc/thread-self/net/udp");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      unsigned ip = 0, port = 0;
      if (std::sscanf(line.c_str(), " %*d: %8X:%4X", &ip, &port) == 2)
        spared.push_back(static_cast<uint16_t>(port));
    }
  }
  LiveRun run;
  int64_t sent = 0;
  {
    auto sinks_first = [&](const std::vector<uint16_t>& receivers) {
      std::vector<uint16_t> all = spared;
      all.insert(all.end(), receivers.begin(), receivers.end());
      return all;
    };
    std::unique_ptr<Attacker> attacker;
    run = track_live("hostile", "", [&](const std::vector<uint16_t>& receivers) {
      attacker = std::make_unique<Attacker>(seed, sinks_first(receivers));
    });
    sent = attacker ? attacker->stop() : 0;
  }
  std::printf("hostile packets: %lld sent (seed %llu)\n", static_cast<long long>(sent),
              static_cast<unsigned long long>(seed));
  EXPECT_GT(sent, 1000);
  const Errors e = check_run(run);
  EXPECT_GT(e.mm.size(), 20u) << run.output;
  for (const char* camera : {"127.0.0.1", "127.0.0.2"}) {
    const auto at = run.output.find(std::string("camera ") + camera + ": ");
    ASSERT_NE(at, std::string::npos) << "no refused packets reported for " << camera << "\n" << run.output;
    EXPECT_GT(std::atoll(run.output.c_str() + at + 8 + std::strlen(camera)), 0) << run.output;
  }
  EXPECT_THAT(run.output, ::testing::HasSubstr("stream packets refused")) << run.output;
}

// --roi-fps: refused without --roi-margin, negative, or above what the cameras take, naming the flag.
TEST_F(LiveTrack, RegionRateBadInputIsAClearError) {
  const fs::path& d = dir_->path();
  const std::string track = bin() + " track --input aravis:127.0.0.1,127.0.0.2 --calib " +
                            q(d / "exit" / "calib.yml") + " --user u --profiles " + q(d / "prof") +
                            " --no-udp --frames 10 ";
  auto r = headtrack::test::run_command(track + "--roi-fps 400 2>&1");
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--roi-fps needs --roi-margin")) << r.output;
  r = headtrack::test::run_command(track + "--roi-margin 16 --roi-fps -5 2>&1");
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--roi-fps")) << r.output;
  Child cams({headtrack::test::headtrack_binary().string(), "fake-cameras", "--recording",
              (d / "exit").string(), "--fps", std::to_string(kFps)},
             d / "bad-rate-cameras.log");
  ASSERT_TRUE(cams.wait_for("serving until interrupted", std::chrono::seconds(10))) << cams.output();
  r = headtrack::test::run_command(track + "--roi-margin 16 --roi-fps 5000 2>&1");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--roi-fps 5000: camera '127.0.0.1'")) << r.output;
  EXPECT_THAT(r.output, ::testing::HasSubstr("1000 fps")) << r.output;
}

}  // namespace
}  // namespace headtrack::capture
