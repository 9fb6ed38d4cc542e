// The live page in a real browser (Debian's chromium, headless): `track --view` on a recording and
// `headtrack view RECORDING --poses --truth`, each screenshot checked for the camera images (the
// recording's frames, where the page's frames say they are) and the face window drawn where the poses
// file says. Skips with a message where chromium is missing. Writes the screenshots beside the test
// (view-track.png; view-readme.png, smaller, is the README's).
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "browser.hpp"
#include "io/recording.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;
using test::camera_area;
using test::chromium;
using test::pixels_of;
using test::screenshot;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

std::string bin() {
  return q(test::headtrack_binary());
}

// A command in the background (its own process, its output to a file), ended with SIGINT.
class Background {
 public:
  Background(const std::string& command, fs::path log) : log_(std::move(log)) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0) stop();
  }
  std::string output() const {
    std::ifstream in(log_);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  // The port of the "view: ... http://127.0.0.1:PORT/" line, waiting for it (-1: the command ended
  // without one).
  int port() {
    const std::regex url(R"(http://127\.0\.0\.1:(\d+)/)");
    for (int i = 0; i < 6000; ++i) {
      std::smatch m;
      const std::string out = output();
      if (std::regex_search(out, m, url)) return std::stoi(m[1]);
      if (::waitpid(pid_, &status_, WNOHANG) == pid_) {
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  // SIGINT, then its exit status.
  int stop() {
    if (pid_ <= 0) return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
    ::kill(pid_, SIGINT);
    ::waitpid(pid_, &status_, 0);
    pid_ = -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int status_ = 0;
};

std::string http_get(int port, const std::string& path, int* status = nullptr) {
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(60, 0);
  auto r = c.Get(path.c_str());
  if (status != nullptr) *status = r ? r->status : -1;
  return r ? r->body : std::string();
}

int64_t json_int(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\":(-?\\d+)"))) return -1;
  return std::stoll(m[1]);
}

// Checks a screenshot of the page showing `frame` of `recording` with `pose` (from the poses file):
// both images are the recording's frame (grey pixels, the drawn windows aside), and the face window's
// green is where the pose's window is, in the tracked image only.
void check_page(const cv::Mat& shot, const fs::path& recording, int64_t frame, const track::Pose& pose) {
  ASSERT_FALSE(shot.empty());
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const cv::Rect area = camera_area(shot, side);
    const cv::Mat want = cv::imread(
        (recording / (side == Side::kLeft ? "left" : "right") / io::frame_file_name(frame)).string(),
        cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(area.size(), want.size()) << "the " << to_string(side) << " image's frame is not on the page";
    cv::Mat bgr = shot(area), grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    double diff = 0;
    int n = 0;
    for (int y = 0; y < want.rows; ++y)
      for (int x = 0; x < want.cols; ++x) {
        const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
        if (std::abs(p[0] - p[1]) > 6 || std::abs(p[1] - p[2]) > 6) continue;  // an overlay
        diff += std::abs(grey.at<uchar>(y, x) - want.at<uchar>(y, x));
        ++n;
      }
    ASSERT_GT(n, want.total() * 8 / 10) << "mostly the camera image, not drawings";
    EXPECT_LT(diff / n, 6.0) << "the " << to_string(side) << " image is frame " << frame << " (JPEG)";
    const cv::Rect green = pixels_of(shot, {0, 255, 0}, area);
    if (side != pose.side) {
      EXPECT_EQ(green.area(), 0) << "the face window is drawn in the tracked image only";
      continue;
    }
    ASSERT_GT(green.area(), 0) << "no face window drawn in the tracked (" << to_string(side) << ") image";
    // The 2-pixel line straddles the window's edges: from x0 - 1 to x1 (inclusive).
    const double x0 = std::round(pose.centre.x - pose.window.width / 2.0) - 1;
    const double y0 = std::round(pose.centre.y - pose.window.height / 2.0) - 1;
    EXPECT_NEAR(green.x - area.x, x0, 2.0);
    EXPECT_NEAR(green.y - area.y, y0, 2.0);
    EXPECT_NEAR(green.width, pose.window.width + 2, 2.0);
    EXPECT_NEAR(green.height, pose.window.height + 2, 2.0);
  }
}

TEST(ViewBrowser, TrackViewAndTheRecordingViewDrawTheFaceWhereThePosesSay) {
  const auto chrome = chromium();
  if (!chrome)
    GTEST_SKIP() << "chromium is not installed (Debian: apt-get install chromium): no browser test";
  test::TempDir tmp;
  const fs::path root = tmp.path();
  // A drawn face (the shared data not needed), a 512-frame training and a 40-frame test recording.
  const std::string target =
      " --target image:" + sim::write_blob_face(root).string() + "@0,0,100,120 --noise 1";
  auto r = test::run_command(bin() + " simulate --out " + q(root / "train") + target +
                             " --trajectory training --frames 512");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(bin() + " simulate --out " + q(root / "test") + target +
                        " --trajectory sweep-x --frames 40 --seed 5");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(bin() + " train --input " + q(root / "train") + " --user u --profiles " +
                        q(root / "profiles") + " --ellipse-left " +
                        sim::first_target_ellipse(root / "train"));
  ASSERT_EQ(r.status, 0) << r.output;

  const fs::path out_dir = fs::path(HEADTRACK_BINARY_DIR) / "tests" / "view";
  fs::create_directories(out_dir);
  const fs::path poses = root / "poses.csv";
  {
    Background track(bin() + " track --input " + q(root / "test") + " --user u --profiles " +
                         q(root / "profiles") + " --no-udp --poses " + q(poses) + " --view 127.0.0.1:0",
                     root / "track.log");
    const int port = track.port();
    ASSERT_GT(port, 0) << track.output();
    // The run ends quickly; the page then stays on its last frame until Ctrl-C.
    std::string state;
    for (int i = 0; i < 3000 && state.find("\"finished\":true") == std::string::npos; ++i) {
      state = http_get(port, "/api/state");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_NE(state.find("\"finished\":true"), std::string::npos) << state << track.output();
    const int64_t frame = json_int(state, "frame");
    EXPECT_EQ(frame, 39) << "the page shows the recording's last frame";
    const auto all = track::read_pose_csv(poses);
    ASSERT_EQ(all.size(), 40U);
    const track::Pose& pose = all[static_cast<size_t>(frame)];
    ASSERT_TRUE(pose.located) << "the test recording's last frame has the face: "
                              << track::pose_csv_row(pose);
    const cv::Mat shot = screenshot(*chrome, "http://127.0.0.1:" + std::to_string(port) + "/",
                                    out_dir / "view-track.png", root / "chrome");
    check_page(shot, root / "test", frame, pose);
    cv::Mat small;
    cv::resize(shot, small, {}, 0.6, 0.6, cv::INTER_AREA);
    cv::imwrite((out_dir / "view-readme.png").string(), small, {cv::IMWRITE_PNG_COMPRESSION, 9});
    EXPECT_EQ(track.stop(), 130) << track.output();  // Ctrl-C ends the page: 128 + SIGINT, as every command
  }
  {
    // The recording view: a located frame from the middle, chosen by the page's #N.
    const auto all = track::read_pose_csv(poses);
    int64_t frame = -1;
    for (int64_t f = 15; f < 35 && frame < 0; ++f)
      if (all[static_cast<size_t>(f)].located) frame = f;
    ASSERT_GE(frame, 0) << "no located frame in 15-34";
    Background view(
        bin() + " view " + q(root / "test") + " --poses " + q(poses) + " --truth --listen 127.0.0.1:0",
        root / "view.log");
    const int port = view.port();
    ASSERT_GT(port, 0) << view.output();
    int status = 0;
    EXPECT_NE(http_get(port, "/").find("id=\"slider\""), std::string::npos);
    const std::string info = http_get(port, "/api/info");
    EXPECT_NE(info.find("\"mode\":\"review\""), std::string::npos) << info;
    EXPECT_NE(info.find("\"frames\":40"), std::string::npos) << info;
    const std::string state = http_get(port, "/api/state?frame=" + std::to_string(frame));
    EXPECT_EQ(json_int(state, "frame"), frame);
    EXPECT_NE(state.find("\"truth_boxes\":[["), std::string::npos) << state;
    http_get(port, "/api/state?frame=40", &status);
    EXPECT_EQ(status, 404);
    const cv::Mat shot =
        screenshot(*chrome, "http://127.0.0.1:" + std::to_string(port) + "/#" + std::to_string(frame),
                   out_dir / "view-review.png", root / "chrome");
    check_page(shot, root / "test", frame, all[static_cast<size_t>(frame)]);
    // The truth's window (magenta) is drawn too, near the face.
    const cv::Rect tracked = camera_area(shot, all[static_cast<size_t>(frame)].side);
    EXPECT_GT(pixels_of(shot, {255, 0, 255}, tracked).area(), 0) << "the truth's window";
    // The page opened by a name that is not loopback's (as from another machine; the name mapped to
    // 127.0.0.1 inside the browser) loads JPEGs instead of BMPs: the same page.
    const cv::Mat remote = screenshot(
        *chrome, "http://headtrack-view.test:" + std::to_string(port) + "/#" + std::to_string(frame),
        out_dir / "view-review-jpeg.png", root / "chrome-remote",
        "'--host-resolver-rules=MAP headtrack-view.test 127.0.0.1'");
    check_page(remote, root / "test", frame, all[static_cast<size_t>(frame)]);
    EXPECT_EQ(view.stop(), 130) << view.output();
  }
  // Refusals name what is wrong.
  r = test::run_command(bin() + " view " + q(root / "nothing"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("nothing"), std::string::npos) << r.output;
  {
    track::Pose outside;
    outside.frame_id = 99;
    std::ofstream bad(root / "bad.csv");
    bad << track::pose_csv_header() << "\n" << track::pose_csv_row(outside) << "\n";
  }
  r = test::run_command(bin() + " view " + q(root / "test") + " --poses " + q(root / "bad.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("frame 99 is not a frame of"), std::string::npos) << r.output;
  r = test::run_command(bin() + " track --input " + q(root / "test") + " --user u --profiles " +
                        q(root / "profiles") + " --no-udp --view 127.0.0.1:99999");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--view"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace headtrack
