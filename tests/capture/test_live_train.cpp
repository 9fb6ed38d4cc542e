// Training from live cameras end to end, in a network namespace: a simulated training recording (a real
// face, franck.mp4, before a Middlebury scene) is served by `headtrack fake-cameras` at 25 fps, and
// `headtrack train --input aravis:127.0.0.1,127.0.0.2 --auto-ellipse --view` records the training
// frames itself, shows them on the training page and trains. Checked: the page's state over HTTP while
// it records (mode, phase, frames recorded of N, the ellipse), the profile, the recording it keeps
// (--keep-recording: a profile trained from it has the same banks, byte for byte), and that the live
// profile tracks a test recording as well as one trained from the simulated recording directly. Ctrl-C
// while recording leaves no profile and no kept recording, exit 130; bad flags exit 2.
//
// The served loop plays the training recording forward then backward, so wherever the cameras' loop
// the live recording starts, the face moves continuously (a recording played in a plain loop jumps back
// at its end).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <regex>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include "../view/browser.hpp"
#include "../view/http_client.hpp"

#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "io/recording.hpp"
#include "live_test_util.hpp"
#include "support/test_support.hpp"

namespace headtrack::capture {
namespace {

using namespace headtrack::capture::test;
using Clock = std::chrono::steady_clock;

constexpr int kFps = 25;
constexpr int kTrainFrames = 128;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

std::string bin() {
  return q(headtrack::test::headtrack_binary());
}

// GET path on 127.0.0.1:port: the status and the body.
std::pair<int, std::string> get(int port, const std::string& path) {
  headtrack::test::HttpSocket s(port);
  if (!s.connected() || !s.get(path)) return {-1, ""};
  s.read_all();
  return {s.status(), s.body()};
}

std::string json_text(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\":\"([^\"]*)\""))) return "";
  return m[1];
}

int64_t json_int(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\":(-?\\d+)"))) return -1;
  return std::stoll(m[1]);
}

// The port of the command's "view: ... http://127.0.0.1:PORT/" line (-1: it ended without one).
int view_port(Child& c) {
  if (!c.wait_for("http://127.0.0.1:", std::chrono::seconds(60))) return -1;
  std::smatch m;
  const std::string out = c.output();
  const std::regex url(R"(http://127\.0\.0\.1:(\d+)/)");
  return std::regex_search(out, m, url) ? std::stoi(m[1]) : -1;
}

// Polls the page's state until `done(state)` or the command ends or `timeout`; the last state.
template <class Pred>
std::string wait_state(Child& c, int port, Pred done, std::chrono::seconds timeout) {
  std::string state;
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end && c.running()) {
    const auto [status, body] = get(port, "/api/state");
    if (status == 200) {
      state = body;
      if (done(state)) return state;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return state;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The tracker performance rate (thesis 5.3.4: correct locks in target-visible frames) of a profile on
// the test recording, its correct-lock rate and its median 3D error.
struct Tracking {
  double performance = 0, correct_lock_rate = 0, error_mm = 0;
};

class LiveTrain : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    netns_ = new Netns();
    dir_ = new headtrack::test::TempDir();
    if (!netns_->ok() || !headtrack::test::data_dir()) return;
    const fs::path& d = dir_->path();
    const auto run = [](const std::string& cmd) {
      const auto r = headtrack::test::run_command(cmd + " 2>&1");
      EXPECT_EQ(r.status, 0) << cmd << "\n" << r.output;
    };
    const std::string scene = " --background middlebury:cones --at 150,0,1100 --fps " + std::to_string(kFps);
    run(bin() + " simulate --out " + q(d / "train") + " --target video --trajectory training --frames " +
        std::to_string(kTrainFrames) + scene + " --frame-format pgm --seed 1");
    // The test recording: the same user before the same scene, moving across and in depth (the face in
    // both views throughout, so the 3D error measures every frame), with sensor noise.
    {
      std::ofstream csv(d / "test.csv");
      csv << "frame,x_mm,y_mm,z_mm\n0,60,-40,1050\n30,250,40,1000\n59,100,0,1100\n";
    }
    run(bin() + " simulate --out " + q(d / "test") +
        " --target video:600 --trajectory csv:" + q(d / "test.csv") +
        " --frames 60 --background middlebury:cones --noise 1 --fps " + std::to_string(kFps) + " --seed 5");
    fs::create_directories(d / "logs");
    // The loop the cameras serve: frames 0..N-1, then N-2..1.
    {
      io::RecordingSource train(d / "train");
      std::vector<std::pair<cv::Mat, cv::Mat>> frames;
      cv::Mat l, r;
      io::FrameInfo info;
      while (train.read(l, r, info)) frames.emplace_back(l.clone(), r.clone());
      io::RecordingWriter w(d / "loop", train.size(), kFps, "training recording forward and back");
      int64_t id = 0;
      const auto put = [&](size_t i) {
        io::FrameInfo fi;
        fi.frame_id = id;
        fi.left_timestamp_ns = fi.right_timestamp_ns = id * 1'000'000'000 / kFps;
        ++id;
        w.write(frames[i].first, frames[i].second, fi);
      };
      for (size_t i = 0; i < frames.size(); ++i) put(i);
      for (size_t i = frames.size() - 2; i >= 1; --i) put(i);
      fs::copy_file(d / "train" / "calib.yml", w.staging_dir() / "calib.yml");
      w.finish();
    }
    // The profile trained from the recording directly, the way the live one is (--auto-ellipse).
    run(bin() + " train --input " + q(d / "train") + " --user direct --profiles " + q(d / "prof") +
        " --auto-ellipse --frames " + std::to_string(kTrainFrames));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete netns_;
    dir_ = nullptr;
    netns_ = nullptr;
  }
  void SetUp() override {
    if (!netns_->ok()) HEADTRACK_MISSING() << "live training needs a network namespace: " << netns_->error();
    if (!headtrack::test::data_dir()) HEADTRACK_MISSING() << headtrack::test::data_dir_hint();
    ASSERT_TRUE(fs::exists(dir_->path() / "loop" / "meta.yml")) << "the set-up failed (see above)";
    ASSERT_TRUE(fs::exists(dir_->path() / "prof" / "direct" / "profile.yml")) << "the set-up failed";
  }

  static std::unique_ptr<Child> serve(const std::string& name) {
    auto cams = std::make_unique<Child>(
        std::vector<std::string>{headtrack::test::headtrack_binary().string(), "fake-cameras", "--recording",
                                 (dir_->path() / "loop").string(), "--fps", std::to_string(kFps)},
        dir_->path() / "logs" / (name + "-cameras.log"));
    EXPECT_TRUE(cams->wait_for("serving until interrupted", std::chrono::seconds(20))) << cams->output();
    return cams;
  }

  static std::unique_ptr<Child> train_live(const std::string& user, const std::vector<std::string>& extra) {
    const fs::path& d = dir_->path();
    std::vector<std::string> argv{headtrack::test::headtrack_binary().string(),
                                  "train",
                                  "--input",
                                  "aravis:127.0.0.1,127.0.0.2",
                                  "--calib",
                                  (d / "loop" / "calib.yml").string(),
                                  "--user",
                                  user,
                                  "--profiles",
                                  (d / "prof").string(),
                                  "--auto-ellipse",
                                  "--fps",
                                  std::to_string(kFps),
                                  "--view",
                                  "127.0.0.1:0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Child>(argv, d / "logs" / (user + "-train.log"));
  }

  static Tracking track_with(const std::string& user) {
    const fs::path& d = dir_->path();
    const fs::path poses = d / "logs" / (user + "-poses.csv");
    const auto r = headtrack::test::run_command(bin() + " track --input " + q(d / "test") + " --user " +
                                                user + " --profiles " + q(d / "prof") +
                                                " --no-udp --serial --poses " + q(poses) + " 2>&1");
    EXPECT_EQ(r.status, 0) << r.output;
    const eval::Truth truth = eval::read_truth_csv(d / "test" / "truth.csv");
    const eval::PoseFile p = eval::read_poses_for(poses, truth);
    eval::LabelMaps labels(d / "test" / "labels", {truth.rig.width, truth.rig.height});
    const eval::Evaluation e = eval::evaluate(truth, p.poses, &labels);
    Tracking t;
    t.performance = e.tracker_performance.value_or(0);
    t.correct_lock_rate = e.correct_lock_rate.value_or(0);
    t.error_mm = eval::position_error(truth, p.poses, e).median_mm;
    std::printf("%s: tracker performance %.3f (%d correct of %d visible), 3D error median %.1f mm\n",
                user.c_str(), t.performance, e.correct_visible, e.target_visible, t.error_mm);
    return t;
  }

  static Netns* netns_;
  static headtrack::test::TempDir* dir_;
};

Netns* LiveTrain::netns_ = nullptr;
headtrack::test::TempDir* LiveTrain::dir_ = nullptr;

TEST_F(LiveTrain, RecordsTrainsAndShowsItOnThePage) {
  const fs::path& d = dir_->path();
  auto cams = serve("live");
  auto train = train_live("live", {"--frames", std::to_string(kTrainFrames), "--countdown", "1",
                                   "--keep-recording", (d / "kept").string(), "--frame-format", "pgm"});
  const int port = view_port(*train);
  ASSERT_GT(port, 0) << train->output();

  const auto [info_status, info] = get(port, "/api/info");
  ASSERT_EQ(info_status, 200);
  EXPECT_EQ(json_text(info, "mode"), "train") << info;
  EXPECT_NE(info.find("\"cameras\":true"), std::string::npos) << info;
  EXPECT_EQ(json_int(info, "frames"), kTrainFrames) << info;
  const auto [page_status, page] = get(port, "/");
  EXPECT_EQ(page_status, 200);
  EXPECT_NE(page.find("trainpanel"), std::string::npos) << "the page has its training mode";

  // While it records: the phase, frames recorded of N, the seed ellipse, the camera image.
  const std::string recording = wait_state(
      *train, port,
      [](const std::string& s) {
        return json_text(s, "phase") == "recording" && json_int(s, "recorded") > 0 &&
               json_int(s, "recorded") < kTrainFrames;
      },
      std::chrono::seconds(60));
  ASSERT_EQ(json_text(recording, "phase"), "recording") << recording << "\n" << train->output();
  EXPECT_EQ(json_int(recording, "frames"), kTrainFrames) << recording;
  EXPECT_EQ(recording.find("\"left_box\":null"), std::string::npos)
      << "the seed ellipse is shown: " << recording;
  const auto [jpeg_status, jpeg] = get(port, "/api/left.jpg");
  EXPECT_EQ(jpeg_status, 200);
  ASSERT_GT(jpeg.size(), 2U);
  EXPECT_EQ(static_cast<unsigned char>(jpeg[0]), 0xFF);
  EXPECT_EQ(static_cast<unsigned char>(jpeg[1]), 0xD8);
  // The count only goes up, to N.
  const std::string later = wait_state(
      *train, port,
      [&](const std::string& s) { return json_int(s, "recorded") > json_int(recording, "recorded"); },
      std::chrono::seconds(60));
  EXPECT_GT(json_int(later, "recorded"), json_int(recording, "recorded")) << later;

  const std::string done = wait_state(
      *train, port, [](const std::string& s) { return json_text(s, "phase") == "done"; },
      std::chrono::seconds(120));
  ASSERT_EQ(json_text(done, "phase"), "done") << done << "\n" << train->output();
  EXPECT_EQ(json_int(done, "recorded"), kTrainFrames);
  EXPECT_EQ(json_int(done, "trained"), kTrainFrames);
  EXPECT_NE(done.find("\"finished\":true"), std::string::npos) << done;
  EXPECT_NE(json_text(done, "message").find((d / "prof" / "live").string()), std::string::npos) << done;
  // The page in a browser: both camera images in their frames, the face window drawn in the left one.
  const auto chrome = headtrack::test::chromium();
  if (!chrome) {
    std::printf("chromium is not installed (Debian: apt-get install chromium): no screenshot of the page\n");
  } else {
    const cv::Mat shot =
        headtrack::test::screenshot(*chrome, "http://127.0.0.1:" + std::to_string(port) + "/",
                                    d / "logs" / "train.png", d / "logs" / "chrome");
    ASSERT_FALSE(shot.empty());
    const cv::Rect left = headtrack::test::camera_area(shot, Side::kLeft);
    const cv::Rect right = headtrack::test::camera_area(shot, Side::kRight);
    EXPECT_EQ(left.size(), cv::Size(320, 240)) << "the left image, in its frame";
    EXPECT_EQ(right.size(), cv::Size(320, 240)) << "the right image, in its frame";
    if (left.area() > 0) {
      EXPECT_GT(headtrack::test::pixels_of(shot, {0, 255, 0}, left).area(), 0)
          << "the face window is drawn in the left image";
    }
  }
  EXPECT_EQ(train->stop(SIGINT), 130) << "the page stays up until Ctrl-C: " << train->output();
  const std::string out = train->output();
  EXPECT_NE(out.find("recorded " + std::to_string(kTrainFrames) + " frames"), std::string::npos) << out;
  ASSERT_TRUE(fs::exists(d / "prof" / "live" / "profile.yml")) << out;

  // The kept recording: every frame, the rig's calibration; trained from, the same banks.
  io::RecordingSource kept(d / "kept");
  EXPECT_EQ(kept.frame_count(), kTrainFrames);
  EXPECT_TRUE(fs::exists(d / "kept" / "calib.yml"));
  const auto r = headtrack::test::run_command(
      bin() + " train --input " + q(d / "kept") + " --user fromkept --profiles " + q(d / "prof") +
      " --auto-ellipse --frames " + std::to_string(kTrainFrames) + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  int banks = 0;
  for (const auto& e : fs::directory_iterator(d / "prof" / "live")) {
    if (e.path().extension() != ".png") continue;
    ++banks;
    EXPECT_EQ(read_file(e.path()), read_file(d / "prof" / "fromkept" / e.path().filename()))
        << e.path().filename() << " differs between the live profile and one trained from its frames";
  }
  EXPECT_EQ(banks, 6) << "recognizer, detector, tracker per camera";

  // Tracking a test recording: as well as the profile trained from the recording directly.
  const Tracking live = track_with("live");
  const Tracking direct = track_with("direct");
  EXPECT_GT(direct.performance, 0.5) << "the direct profile tracks (else the comparison says nothing)";
  EXPECT_GE(live.performance, direct.performance - 0.1);
  EXPECT_GE(live.correct_lock_rate, direct.correct_lock_rate - 0.1);
  EXPECT_LE(live.error_mm, direct.error_mm * 1.5 + 5);
}

TEST_F(LiveTrain, CtrlCWhileRecordingLeavesNoProfileAndNoRecording) {
  const fs::path& d = dir_->path();
  auto cams = serve("interrupted");
  auto train = train_live(
      "cut", {"--frames", "512", "--countdown", "0", "--keep-recording", (d / "cut-kept").string()});
  const int port = view_port(*train);
  ASSERT_GT(port, 0) << train->output();
  const std::string recording = wait_state(
      *train, port, [](const std::string& s) { return json_int(s, "recorded") > 0; },
      std::chrono::seconds(60));
  ASSERT_EQ(json_text(recording, "phase"), "recording") << recording << "\n" << train->output();
  EXPECT_LT(json_int(recording, "recorded"), 512);
  EXPECT_EQ(train->stop(SIGINT), 130) << train->output();
  const std::string out = train->output();
  EXPECT_NE(out.find("no profile written"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(d / "prof" / "cut"));
  EXPECT_FALSE(fs::exists(d / "cut-kept"));
  for (const fs::path& where : {d, d / "prof"})
    for (const auto& e : fs::directory_iterator(where))
      EXPECT_EQ(e.path().filename().string().find("cut"), std::string::npos) << "left behind: " << e.path();
}

// Flags that do not go together are refused before any camera is opened.
TEST(LiveTrainFlags, BadFlagsAreUsageErrors) {
  headtrack::test::TempDir tmp;
  const std::string base =
      bin() + " train --user u --profiles " + q(tmp.path() / "prof") + " --auto-ellipse ";
  const auto check = [&](const std::string& args, const std::string& names) {
    const auto r = headtrack::test::run_command(base + args + " 2>&1");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << args << "\n" << r.output;
    EXPECT_NE(r.output.find("headtrack: error:"), std::string::npos) << r.output;
  };
  const std::string rec = "--input " + q(tmp.path() / "rec");
  check(rec + " --fps 50", "--fps is for live cameras");
  check(rec + " --countdown 1", "--countdown is for live cameras");
  check(rec + " --keep-recording " + q(tmp.path() / "k"), "--keep-recording is for live cameras");
  check("--input aravis:127.0.0.1,127.0.0.2", "pass --calib");
  check("--input aravis:127.0.0.1,127.0.0.2 --calib c.yml --frame-format pgm", "give --keep-recording");
  check("--input aravis:127.0.0.1,127.0.0.2 --calib c.yml --view 127.0.0.1:http", "--view");
  EXPECT_FALSE(fs::exists(tmp.path() / "prof"));
}

}  // namespace
}  // namespace headtrack::capture
