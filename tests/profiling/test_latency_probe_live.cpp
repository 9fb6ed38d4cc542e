// The latency probe end to end on live cameras: Aravis's GigE Vision fake camera (in a network namespace of
// its own, over its loopback) delivering the stereo pair side by side, whose image is the probe's square
// as it was a set delay ago (the monitor and the optics), 1000 fps, the session and tracker as
// `latency-probe` builds them, UDP packets to real sockets. The probe must measure the delay: no flip
// seen earlier than it, the median within 1 ms of the delay plus half a frame period (the mean wait for
// the next frame), for two delays. Cameras whose image does not follow the square are refused, by the
// command too. About 12 s; skips without root.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <opencv2/core.hpp>
#include <thread>

#include "../view/http_client.hpp"
#include "calib/stereo_calibration.hpp"
#include "capture/aravis/fake_cameras.hpp"
#include "capture/live_test_util.hpp"
#include "engine/core/latency_record.hpp"
#include "engine/flow/session.hpp"
#include "engine/output/udp_sender.hpp"
#include "profiling/latency_probe.hpp"
#include "sim/rig.hpp"
#include "support/test_support.hpp"
#include "support/udp_sink.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"

namespace headtrack::profiling {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const cv::Size kImage{64, 48};
constexpr double kFps = 1000;  // the fake camera's fastest: a frame every millisecond

// The square as the cameras see it: the probe's flips, each `delay` after it commanded them (steady
// clock), drawn as a dark or a bright image with a fixed texture. Read on the cameras' threads while the
// probe writes: an append-only list published by its count.
class DelayedSquare final : public ProbeDisplay {
 public:
  explicit DelayedSquare(int64_t delay_ns) : delay_ns_(delay_ns) {
    cv::Mat texture(kImage.height, 2 * kImage.width, CV_8UC1);  // left | right
    cv::RNG rng(5);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 20);
    grey_ = texture + 118;
    dark_ = texture + 20;
    bright_ = texture + 215;
  }
  void show(int64_t, bool white, int64_t commanded_ns) override {
    const int n = count_.load(std::memory_order_relaxed);
    if (n >= kMax) return;
    at_[static_cast<size_t>(n)] = commanded_ns;
    white_[static_cast<size_t>(n)] = white;
    count_.store(n + 1, std::memory_order_release);
  }
  // FakeCameraOptions::content: what the camera sees now.
  void draw(cv::Mat& frame) const {
    const int64_t seen = engine::steady_now_ns() - delay_ns_;
    const int n = count_.load(std::memory_order_acquire);
    const cv::Mat* image = &grey_;
    for (int i = n - 1; i >= 0; --i)
      if (at_[static_cast<size_t>(i)] <= seen) {
        image = white_[static_cast<size_t>(i)] ? &bright_ : &dark_;
        break;
      }
    image->copyTo(frame);
  }

 private:
  static constexpr int kMax = 4096;
  int64_t delay_ns_;
  cv::Mat grey_, dark_, bright_;
  std::array<int64_t, kMax> at_{};
  std::array<bool, kMax> white_{};
  std::atomic<int> count_{0};
};

class LatencyProbeLive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    netns_ = new capture::test::Netns();
    dir_ = new test::TempDir();
    // The rig (the simulator's, at 64 x 48) and a profile for it: a 16 x 20 face of random banks (the
    // square has no face; the tracker searches for it on every frame, as it would for the user).
    const fs::path calib = dir_->path() / "calib.yml";
    sim::RigConfig rc;
    rc.size = kImage;
    calib::save_calibration(sim::Rig(rc).calibration(), calib);
    const track::Rig rig = track::open_rig("aravis-sbs:127.0.0.1", kImage, calib, std::nullopt);
    track::Profile p;
    p.user = "probe";
    p.face = {16, 20};
    p.rig = rig.id;
    p.training_frames = 8;
    cv::RNG rng(9);
    for (net::SomBank* bank : {&p.left.recognizer, &p.left.detector, &p.left.tracker}) {
      *bank = net::SomBank(16, 20);
      std::vector<uint8_t> v(bank->length());
      for (int i = 0; i < 8; ++i) {
        for (auto& x : v) x = static_cast<uint8_t>(rng.uniform(0, 256));
        bank->push_back(v.data());
      }
    }
    p.right = p.left;
    track::save_profile(dir_->path() / "profiles", p);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete netns_;
  }
  void SetUp() override {
    if (!netns_->ok())
      HEADTRACK_MISSING() << "the latency probe's live test needs a network namespace: " << netns_->error();
  }

  // Two fake cameras drawing `square`, the session as `latency-probe` builds it, and the probe.
  ProbeReport run(DelayedSquare& square, const ProbeOptions& o, test::UdpSink& opentrack,
                  test::UdpSink& headtrack) {
    capture::FakeCameraOptions fo;
    fo.fps = kFps;
    // The camera is the world: SCHED_FIFO (root, as the namespace needs), so its frames are taken on time
    // on a loaded machine; the threads that receive and read them above it, as `--realtime 30` sets them.
    fo.realtime_priority = 20;
    fo.content = [&square](int64_t, cv::Mat& frame) { square.draw(frame); };
    auto loop = std::make_shared<const std::vector<cv::Mat>>(
        std::vector<cv::Mat>{cv::Mat(kImage.height, 2 * kImage.width, CV_8UC1)});
    capture::FakeCamera camera(loop, "127.0.0.1", "probe", fo);
    engine::flow::SessionDescription d;
    d.input = "aravis-sbs:127.0.0.1";
    d.input_options.cameras.fps = kFps;
    d.input_options.cameras.realtime_priority = 30;
    d.graph.capture_priority = 30;
    d.calib = dir_->path() / "calib.yml";
    d.profiles = dir_->path() / "profiles";
    d.user = "probe";
    d.udp = engine::output::udp_config(opentrack.endpoint(), headtrack.endpoint());
    LatencyProbe probe(o);
    d.tap = probe.tap();
    engine::flow::Session session(d);
    return probe.run(session, square);
  }

  static ProbeOptions options() {
    ProbeOptions o;
    o.flips = 40;
    o.interval_ms = 25;
    o.settle_ms = 300;
    o.timeout_ms = 1000;
    o.seed = test::seed();
    return o;
  }

  static capture::test::Netns* netns_;
  static test::TempDir* dir_;
};
capture::test::Netns* LatencyProbeLive::netns_ = nullptr;
test::TempDir* LatencyProbeLive::dir_ = nullptr;

TEST_F(LatencyProbeLive, MeasuresTheDelayTheSquareIsSeenAfterWithinAMillisecond) {
  std::printf("seed %llu\n", static_cast<unsigned long long>(test::seed()));
  for (const int delay_ms : {7, 31}) {
    SCOPED_TRACE(delay_ms);
    DelayedSquare square(delay_ms * 1'000'000LL);
    test::UdpSink opentrack, headtrack;
    ASSERT_TRUE(opentrack.ok() && headtrack.ok());
    const ProbeReport r = run(square, options(), opentrack, headtrack);
    std::printf("delay %d ms:\n%s", delay_ms, r.text().c_str());
    ASSERT_EQ(r.flips.size(), 40u);
    EXPECT_EQ(r.missed, 0);
    EXPECT_EQ(r.seen, 40);
    EXPECT_NEAR(r.levels.black[0], 30, 3);  // the texture's mean is about 10
    EXPECT_NEAR(r.levels.white[1], 225, 3);
    EXPECT_DOUBLE_EQ(r.camera_fps, kFps);
    ASSERT_EQ(r.input.count, 40u);
    // What the probe measures is the delay, plus the wait for the camera's next frame (0 to 1 ms: 0.5 ms
    // on average), plus the frame's way to memory: the median within 1 ms of delay + half a period.
    const double median_ms = static_cast<double>(r.input.p50) / 1e6;
    EXPECT_NEAR(median_ms, delay_ms + 0.5 * 1000 / kFps, 1.0);
    for (const ProbeFlip& f : r.flips) {
      if (f.input_ns >= 0) {
        EXPECT_GE(f.input_ns, delay_ms * 1'000'000LL) << "flip " << f.flip;  // never early
      }
      EXPECT_GE(f.end_to_end_ns, f.input_ns) << "flip " << f.flip;
      EXPECT_GE(f.end_to_end_ns, delay_ms * 1'000'000LL) << "flip " << f.flip;
    }
    // The packets left: a headtrack packet per frame output (no opentrack packet: no 3D position).
    const auto datagrams = headtrack.finish();
    EXPECT_GE(r.session.headtrack_sent, 40u);
    EXPECT_EQ(datagrams.size(), r.session.headtrack_sent);
    EXPECT_EQ(r.session.opentrack_sent, 0u);
  }
}

TEST_F(LatencyProbeLive, CamerasThatDoNotSeeTheSquareAreRefused) {
  // A square drawn for nobody: the cameras' image stays grey.
  DelayedSquare square(1'000'000'000'000LL);
  test::UdpSink opentrack, headtrack;
  ProbeOptions o = options();
  o.settle_ms = 200;
  try {
    run(square, o, opentrack, headtrack);
    ADD_FAILURE() << "no error";
  } catch (const ProbeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the left camera does not see the square change: black level"));
  }
}

// A free TCP port on 127.0.0.1 (bound, then released for the command to take).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(fd);
  return port;
}

TEST_F(LatencyProbeLive, TheCommandServesTheSquareWaitsForThePageAndRefusesCamerasThatDoNotSeeIt) {
  // The camera serves a grey image whatever the page shows; the page is this test asking for the square.
  DelayedSquare square(1'000'000'000'000LL);
  capture::FakeCameraOptions fo;
  fo.fps = 200;
  fo.content = [&square](int64_t, cv::Mat& frame) { square.draw(frame); };
  auto loop = std::make_shared<const std::vector<cv::Mat>>(
      std::vector<cv::Mat>{cv::Mat(kImage.height, 2 * kImage.width, CV_8UC1)});
  capture::FakeCamera camera(loop, "127.0.0.1", "probe", fo);
  const int port = free_port();
  ASSERT_GT(port, 0);
  test::CommandResult r;
  std::thread command([&] {
    r = test::run_command(
        "'" + test::headtrack_binary().string() + "' latency-probe --input aravis-sbs:127.0.0.1 --calib '" +
        (dir_->path() / "calib.yml").string() + "' --profiles '" + (dir_->path() / "profiles").string() +
        "' --user probe --no-udp --settle 200 --view 127.0.0.1:" + std::to_string(port));
  });
  bool asked = false;
  for (int i = 0; i < 600 && !asked; ++i) {
    test::HttpSocket page(port);
    if (page.connected() && page.get("/api/probe?after=0")) {
      page.read_all();
      asked = page.status() == 200 && page.body().find("\"flip\":") != std::string::npos;
    }
    if (!asked) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  command.join();
  EXPECT_TRUE(asked);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("open http://127.0.0.1:" + std::to_string(port) + "/ on the monitor"));
  EXPECT_THAT(r.output, HasSubstr("the page is open"));
  EXPECT_THAT(r.output,
              HasSubstr("headtrack: error: latency probe: the left camera does not see the square change"));
}

}  // namespace
}  // namespace headtrack::profiling
